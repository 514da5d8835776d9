// Decodes one binary world layer off the page's thread (layers.js starts one per layer).

import { decodeLayer, range } from "./layers.js";

self.onmessage = async ({ data }) => {
  try {
    const values = await decodeLayer(data.name, data.item, data.height, data.width);
    const [min, max] = range(values);
    self.postMessage({ values, min, max }, [values.buffer]);
  } catch (error) {
    self.postMessage({ error: String((error && error.message) || error) });
  }
};
