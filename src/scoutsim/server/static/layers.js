// A world's layers and an operation's knowledge as typed arrays, and the heatmap
// images drawn from them.
//
// World files (docs/worlds.md) hold layers as nested lists (version 1) or, for a world
// over 65,536 cells, as {"codec": "shuffle8-zlib-base64", "dtype": "float64", "shape",
// "data"}: float64 little-endian values with their eight bytes regrouped by
// significance (all first bytes, then all second bytes, ...), zlib, base64. Both
// become one Float64Array per layer, row by row, decoded once per world.

export const CODEC = "shuffle8-zlib-base64";

const decoded = new WeakMap(); // world object -> Promise of {name: {values, min, max}}

function base64Bytes(text) {
  if (typeof Uint8Array.fromBase64 === "function") return Uint8Array.fromBase64(text);
  const binary = atob(text);
  const bytes = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; i++) bytes[i] = binary.charCodeAt(i);
  return bytes;
}

async function inflate(bytes) {
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("deflate"));
  return new Uint8Array(await new Response(stream).arrayBuffer());
}

// the inverse of the byte shuffle: byte b of value i sits at b * cells + i
function unshuffle(shuffled, cells) {
  const bytes = new Uint8Array(cells * 8);
  for (let b = 0; b < 8; b++) {
    const plane = shuffled.subarray(b * cells, (b + 1) * cells);
    for (let i = 0, j = b; i < cells; i++, j += 8) bytes[j] = plane[i];
  }
  return new Float64Array(bytes.buffer); // the platform's order: little-endian on every browser's hardware
}

export async function decodeLayer(name, item, height, width) {
  const cells = height * width;
  if (Array.isArray(item)) {
    const values = new Float64Array(cells);
    item.forEach((row, r) => values.set(row, r * width));
    return values;
  }
  if (!item || item.codec !== CODEC || item.dtype !== "float64") throw new Error(`layer ${name}: unknown encoding`);
  const shuffled = await inflate(base64Bytes(item.data));
  if (shuffled.length !== cells * 8) throw new Error(`layer ${name}: ${shuffled.length} bytes, expected ${cells * 8}`);
  return unshuffle(shuffled, cells);
}

export function range(values) {
  let lo = Infinity, hi = -Infinity;
  for (let i = 0; i < values.length; i++) { const v = values[i]; if (v < lo) lo = v; if (v > hi) hi = v; }
  return [lo, hi];
}

// a binary layer decoded in a worker of its own, so that the page stays responsive
// and the layers of a big world decode side by side
function decodeInWorker(name, item, height, width) {
  return new Promise((resolve, reject) => {
    const worker = new Worker(new URL("./decode-worker.js", import.meta.url), { type: "module" });
    worker.onmessage = ({ data }) => { worker.terminate(); if (data.error) reject(new Error(data.error)); else resolve(data); };
    worker.onerror = (event) => { worker.terminate(); reject(new Error(event.message || `layer ${name}: the decoder failed`)); };
    worker.postMessage({ name, item, height, width });
  });
}

async function decodeEntry(name, item, height, width) {
  if (!Array.isArray(item) && typeof Worker === "function") return decodeInWorker(name, item, height, width);
  const values = await decodeLayer(name, item, height, width);
  const [min, max] = range(values);
  return { values, min, max };
}

// {name: {values: Float64Array, min, max}} for every layer of `world`, decoded once
export function worldLayers(world) {
  if (!decoded.has(world)) {
    decoded.set(world, Promise.all(Object.entries(world.layers).map(async ([name, item]) =>
      [name, await decodeEntry(name, item, world.height, world.width)])).then(Object.fromEntries));
  }
  return decoded.get(world);
}

// ---------- knowledge: the event that first revealed each cell ----------

// Per element, the known cells sorted by the event that revealed them:
// {cells: Int32Array of row * width + col, events: Int32Array, ascending}. The API
// sends grids for small worlds and {index, event} lists for big ones (docs/server.md).
const indexed = new WeakMap();

export function knowledgeIndex(knowledge, width) {
  if (!indexed.has(knowledge)) {
    const index = {};
    for (const [element, first] of Object.entries(knowledge.first_known)) {
      let cells = [], events = [];
      if (Array.isArray(first)) {
        first.forEach((row, r) => row.forEach((k, c) => { if (k >= 0) { cells.push(r * width + c); events.push(k); } }));
      } else {
        cells = first.index;
        events = first.event;
      }
      const order = Array.from(cells.keys()).sort((a, b) => events[a] - events[b] || cells[a] - cells[b]);
      index[element] = { cells: Int32Array.from(order, (i) => cells[i]), events: Int32Array.from(order, (i) => events[i]) };
    }
    indexed.set(knowledge, index);
  }
  return indexed.get(knowledge);
}

// how many of the sorted `events` are at most `k`
export function knownBy(events, k) {
  let lo = 0, hi = events.length;
  while (lo < hi) { const mid = (lo + hi) >> 1; if (events[mid] <= k) lo = mid + 1; else hi = mid; }
  return lo;
}

// ---------- colours ----------

// elevation: grey from #3a3a3a (lowest) to #f2f2f2 (highest)
export function grey(t) { const g = 58 + 184 * t; return [g, g, g]; }
// a value layer: viridis (perceptually uniform, readable in grey and by most colour-blind
// readers), nine stops from its lowest value to its highest
export const VIRIDIS = [[68, 1, 84], [71, 44, 122], [59, 81, 139], [44, 113, 142], [33, 144, 141],
  [39, 173, 129], [92, 200, 99], [170, 220, 50], [253, 231, 37]];
// water depth: blues from the shallowest water to the deepest; a dry cell shows what lies beneath
export const WATER = [[198, 219, 239], [107, 174, 214], [49, 130, 189], [8, 81, 156], [8, 48, 107]];
export const WATER_LAYER = "Water Depth";
export const LAYER_ALPHA = 0.85; // a layer's colour over the elevation beneath it

// the colour at t in [0, 1] along evenly spaced stops
export function ramp(stops, t) {
  const x = Math.min(Math.max(t, 0), 1) * (stops.length - 1);
  const i = Math.min(Math.floor(x), stops.length - 2), f = x - i;
  return [0, 1, 2].map((k) => stops[i][k] + f * (stops[i + 1][k] - stops[i][k]));
}

// the colour of `value` of layer `name` (its {min, max}) over `under`
export function layerColour(name, layer, value, under) {
  let colour;
  if (name === WATER_LAYER) {
    if (!(value > 0)) return under;
    colour = ramp(WATER, layer.max > 0 ? value / layer.max : 1);
  } else {
    const span = layer.max - layer.min;
    colour = ramp(VIRIDIS, span > 0 ? (value - layer.min) / span : 0.5);
  }
  return [0, 1, 2].map((k) => LAYER_ALPHA * colour[k] + (1 - LAYER_ALPHA) * under[k]);
}

// a CSS gradient of a layer's scale, for its legend
export function scaleGradient(name) {
  const stops = name === WATER_LAYER ? WATER : VIRIDIS;
  return `linear-gradient(to right, ${stops.map((c) => `rgb(${c.join(",")})`).join(", ")})`;
}

const RED = [220, 0, 0], RED_ALPHA = 0.9;
export const WHITE = [255, 255, 255];
export const UNKNOWN = [200, 200, 200]; // an unscanned cell of the internal map

function scaled(layer) {
  const span = layer.max - layer.min;
  return span > 0 ? (v) => (v - layer.min) / span : () => 0.5;
}

export function put(data, i, rgb) {
  const o = 4 * i;
  data[o] = rgb[0]; data[o + 1] = rgb[1]; data[o + 2] = rgb[2]; data[o + 3] = 255;
}

// The true world at one pixel per cell: elevation in grey (or white), the chosen
// layer over it in its scale (layerColour), the chosen anomaly's cells in red.
export function worldImage(world, layers, { elevation, layer, anomaly }) {
  const cells = world.height * world.width;
  const image = new ImageData(world.width, world.height);
  const data = image.data;
  const base = elevation && layers.Elevation ? layers.Elevation : null;
  const over = layer && layers[layer] ? layers[layer] : null;
  const bv = base && base.values, bLo = base && base.min, bSpan = base ? base.max - base.min : 0;
  const ov = over && over.values;
  for (let i = 0, o = 0; i < cells; i++, o += 4) {
    let rgb = WHITE;
    if (bv) { const g = 58 + 184 * (bSpan > 0 ? (bv[i] - bLo) / bSpan : 0.5); rgb = [g, g, g]; }
    if (ov) rgb = layerColour(layer, over, ov[i], rgb);
    data[o] = rgb[0]; data[o + 1] = rgb[1]; data[o + 2] = rgb[2]; data[o + 3] = 255;
  }
  if (anomaly) {
    for (const a of world.anomalies) {
      if (a.anomaly !== anomaly) continue;
      for (const [r, c] of a.cells) {
        const i = r * world.width + c, o = 4 * i;
        put(data, i, [0, 1, 2].map((k) => RED_ALPHA * RED[k] + (1 - RED_ALPHA) * data[o + k]));
      }
    }
  }
  return image;
}

// The colour of a known cell of the internal map (grey elevation, or the layer's scale over white).
export function knownColour(layer, asElevation, name) {
  const t = scaled(layer);
  return asElevation ? (i) => grey(t(layer.values[i])) : (i) => layerColour(name, layer, layer.values[i], WHITE);
}
