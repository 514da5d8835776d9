// Visualization page (thesis 3.6.3) and operation log (3.6.3.5).
// The display draws the grid with plotly heatmaps: elevation in grey (toggle), one
// element layer as a transparent green overlay, one anomaly type in red, the
// selected cell outlined; with an operation, the agent's path so far and, beside the
// true world, the agent's internal map at the current event.

import { api, components, fmt, h, session, showStatus, ApiError } from "./api.js";
import { formFromTemplate } from "./forms.js";

const GREEN = [[0, "rgba(0,110,40,0.10)"], [1, "rgba(0,150,40,0.85)"]];
const GREY = [[0, "#3a3a3a"], [1, "#f2f2f2"]];
const RED = [[0, "rgba(220,0,0,0.9)"], [1, "rgba(220,0,0,0.9)"]];

// display options survive moving between worlds and pages
const view = { elevation: true, layer: null, anomaly: null, cell: null, event: 0 };

function layerRange(values) {
  let lo = Infinity, hi = -Infinity;
  for (const row of values) for (const v of row) { if (v < lo) lo = v; if (v > hi) hi = v; }
  return [lo, hi];
}

function anomalyKinds(world) {
  return [...new Set(world.anomalies.map((a) => a.anomaly))];
}

function anomalyMask(world, kind) {
  const z = Array.from({ length: world.height }, () => Array(world.width).fill(null));
  for (const a of world.anomalies) if (a.anomaly === kind) for (const [r, c] of a.cells) z[r][c] = 1;
  return z;
}

function units(reg) {
  return Object.fromEntries(reg.elements.map((e) => [e.name, e.unit]));
}

function cellShape(cell, color = "#1060ff") {
  if (!cell) return [];
  const [r, c] = cell;
  return [{ type: "rect", x0: c - 0.5, x1: c + 0.5, y0: r - 0.5, y1: r + 0.5, line: { color, width: 3 } }];
}

function layout(world, title) {
  return {
    title: { text: title, font: { size: 13 } },
    margin: { l: 40, r: 10, t: 30, b: 30 },
    xaxis: { range: [-0.5, world.width - 0.5], constrain: "domain", showgrid: false, zeroline: false, title: { text: "column" } },
    yaxis: { range: [world.height - 0.5, -0.5], scaleanchor: "x", showgrid: false, zeroline: false, title: { text: "row" } },
    plot_bgcolor: "#ffffff", showlegend: false, hovermode: "closest", dragmode: false,
  };
}

function heatmap(z, colorscale, name, extra = {}) {
  return { type: "heatmap", z, colorscale, showscale: false, name, hoverongaps: false,
           hovertemplate: `row %{y}, col %{x}<br>${name}: %{z:.3f}<extra></extra>`, ...extra };
}

function displayTraces(world, path, position) {
  const traces = [];
  if (view.elevation && world.layers.Elevation) traces.push(heatmap(world.layers.Elevation, GREY, "Elevation"));
  if (view.layer && world.layers[view.layer]) {
    const [lo, hi] = layerRange(world.layers[view.layer]);
    traces.push(heatmap(world.layers[view.layer], GREEN, view.layer, { zmin: lo, zmax: hi === lo ? lo + 1 : hi }));
  }
  if (!traces.length) {
    // keep the grid clickable when every layer is hidden
    traces.push(heatmap(world.layers[Object.keys(world.layers)[0]], [[0, "rgba(0,0,0,0)"], [1, "rgba(0,0,0,0)"]],
      Object.keys(world.layers)[0]));
  }
  if (view.anomaly) traces.push(heatmap(anomalyMask(world, view.anomaly), RED, view.anomaly, { zmin: 0, zmax: 1,
    hovertemplate: `row %{y}, col %{x}<br>${view.anomaly}<extra></extra>` }));
  if (path && path.length) {
    traces.push({ type: "scatter", mode: "lines+markers", x: path.map((p) => p[1]), y: path.map((p) => p[0]),
                  line: { color: "#ff8c00", width: 2 }, marker: { size: 5, color: "#ff8c00" }, name: "path",
                  hovertemplate: "path: row %{y}, col %{x}<extra></extra>" });
    traces.push({ type: "scatter", mode: "markers", x: [position[1]], y: [position[0]], name: "agent",
                  marker: { size: 13, color: "#1060ff", symbol: "circle", line: { color: "white", width: 2 } },
                  hovertemplate: "agent: row %{y}, col %{x}<extra></extra>" });
  }
  return traces;
}

function legendPanel(world, reg) {
  const unit = units(reg);
  const elevation = world.layers.Elevation ? layerRange(world.layers.Elevation) : null;
  const worldPart = h("section", { id: "legend-world" }, h("h3", {}, "Environment"),
    h("dl", {}, h("dt", {}, "name"), h("dd", { id: "legend-name" }, world.name),
      h("dt", {}, "size"), h("dd", { id: "legend-size" }, `${world.height} × ${world.width} cells, ${fmt(world.scale)} ft per cell`),
      h("dt", {}, "elevation"), h("dd", { id: "legend-elevation" },
        elevation ? `min ${fmt(elevation[0])} ft, max ${fmt(elevation[1])} ft` : "no elevation layer"),
      world.template ? [h("dt", {}, "template"), h("dd", {}, `${world.template} (seed ${world.seed})`)] : null));
  let layerPart;
  if (view.layer && world.layers[view.layer]) {
    const [lo, hi] = layerRange(world.layers[view.layer]);
    const here = view.cell ? world.layers[view.layer][view.cell[0]][view.cell[1]] : null;
    layerPart = h("section", { id: "legend-layer" }, h("h3", {}, `Layer: ${view.layer}`),
      h("dl", {}, h("dt", {}, "min"), h("dd", { id: "legend-layer-min" }, `${fmt(lo)} ${unit[view.layer] || ""}`),
        h("dt", {}, "max"), h("dd", { id: "legend-layer-max" }, `${fmt(hi)} ${unit[view.layer] || ""}`),
        h("dt", {}, "selected cell"), h("dd", { id: "legend-layer-value" }, here === null ? "no cell selected" : `${fmt(here, 3)} ${unit[view.layer] || ""}`)));
  } else {
    layerPart = h("section", { id: "legend-layer" }, h("h3", {}, "Layer"), h("p", { class: "muted" }, "no layer selected"));
  }
  let cellPart;
  if (view.cell) {
    const [r, c] = view.cell;
    const inAnomaly = world.anomalies.filter((a) => a.cells.some(([ar, ac]) => ar === r && ac === c)).map((a) => a.anomaly);
    cellPart = h("section", { id: "legend-cell" }, h("h3", {}, "Cell"),
      h("p", { id: "legend-cell-position" }, `(row ${r}, col ${c})`),
      h("dl", { id: "legend-cell-values" }, Object.keys(world.layers).flatMap((name) => [
        h("dt", {}, name), h("dd", { "data-element": name }, `${fmt(world.layers[name][r][c], 3)} ${unit[name] || ""}`)])),
      inAnomaly.length ? h("p", { id: "legend-cell-anomaly" }, `anomaly: ${inAnomaly.join(", ")}`) : null);
  } else {
    cellPart = h("section", { id: "legend-cell" }, h("h3", {}, "Cell"), h("p", { class: "muted" }, "click a cell to select it"));
  }
  return h("aside", { class: "legend", id: "legend" }, worldPart, layerPart, cellPart);
}

function toolbar(world, redraw) {
  const radio = (group, value, label, checked) => {
    const input = h("input", { type: "radio", name: group, id: `${group}-${label.replace(/\W+/g, "_")}`, value });
    input.checked = checked;
    input.addEventListener("change", () => { view[group] = value || null; redraw(); });
    return h("label", { class: "choice" }, input, ` ${label}`);
  };
  const elevation = h("input", { type: "checkbox", id: "toggle-elevation" });
  elevation.checked = view.elevation;
  elevation.addEventListener("change", () => { view.elevation = elevation.checked; redraw(); });
  const layers = Object.keys(world.layers);
  const kinds = anomalyKinds(world);
  return h("aside", { class: "toolbar", id: "toolbar" },
    h("section", {}, h("h3", {}, "Elevation"), h("label", { class: "choice" }, elevation, " show elevation")),
    h("section", { id: "layer-radios" }, h("h3", {}, "Current layer"), radio("layer", "", "none", !view.layer),
      layers.map((name) => radio("layer", name, name, view.layer === name))),
    h("section", { id: "anomaly-radios" }, h("h3", {}, "Current anomaly"), radio("anomaly", "", "none", !view.anomaly),
      kinds.map((kind) => radio("anomaly", kind, kind, view.anomaly === kind))));
}

function mainMenu(current, rerender) {
  const nameInput = h("input", { type: "text", id: "save-name", placeholder: "name in the workspace",
    value: (current.world.name || "world").replace(/[^A-Za-z0-9_.-]/g, "-") });
  const force = h("input", { type: "checkbox", id: "save-force" });
  const save = async (kind) => {
    try {
      const body = kind === "world" ? { name: nameInput.value, world: current.world, force: force.checked }
        : { name: nameInput.value, template: current.template, force: force.checked };
      const reply = await api(kind === "world" ? "/api/worlds" : "/api/templates", body);
      showStatus(`saved ${kind} ${reply.saved}`);
    } catch (error) {
      if (error instanceof ApiError) showStatus(error.message, "error"); else throw error;
    }
  };
  const regenerate = async () => {
    const seed = Math.floor(Math.random() * 2 ** 31);
    const reply = await api("/api/worlds/build", { template: current.template, seed });
    session.current = { ...current, world: reply.world, seed, operation: null, knowledge: null };
    view.cell = null;
    rerender();
    showStatus(`regenerated with seed ${seed}`);
  };
  const edit = async () => { await formFromTemplate(current.template); location.hash = "#/custom/review"; };
  return h("nav", { class: "main-menu", id: "main-menu" },
    h("button", { type: "button", id: "menu-home", onclick: () => { location.hash = "#/"; } }, "Home"),
    h("button", { type: "button", id: "menu-regenerate", disabled: !current.template, onclick: regenerate }, "Regenerate"),
    h("button", { type: "button", id: "menu-edit", disabled: !current.template, onclick: edit }, "Edit template"),
    h("span", { class: "save-group" }, nameInput, h("label", { class: "choice" }, force, " replace"),
      h("button", { type: "button", id: "menu-save-template", disabled: !current.template, onclick: () => save("template") }, "Save template"),
      h("button", { type: "button", id: "menu-save-world", onclick: () => save("world") }, "Save world")));
}

function knownAt(knowledge, element, eventIndex, world) {
  const first = knowledge.first_known[element];
  return world.layers[element].map((row, r) => row.map((v, c) => (first[r][c] >= 0 && first[r][c] <= eventIndex ? v : null)));
}

function operationPanel(current, update) {
  const events = current.operation.events;
  const last = events.length - 1;
  const step = (delta) => { view.event = Math.max(0, Math.min(last, view.event + delta)); update(); };
  const button = (id, label, delta, title) => h("button", { type: "button", id, title, onclick: () => step(delta) }, label);
  const e = events[view.event];
  const health = e ? e.state.health + e.healthChange : null;
  const energy = e ? e.state.energyLevel + e.energyChange : null;
  const summary = current.operation.summary;
  return h("section", { class: "operation-log", id: "operation-log" },
    h("h3", {}, "Operation log"),
    h("p", { class: "muted" }, `${current.operation.goal} by ${current.operation.controller}, seed ${current.operation.seed}, `
      + `sensors ${current.operation.sensors.join(", ")} · ended by ${summary.end_reason} after ${summary.actions} actions, `
      + `goal completion ${fmt(summary.goal_completion, 1)} %`),
    h("div", { class: "buttons" }, button("event-back-10", "<<<", -10, "back 10 events"), button("event-back-1", "<", -1, "back 1 event"),
      button("event-forward-1", ">", 1, "forward 1 event"), button("event-forward-10", ">>>", 10, "forward 10 events")),
    e ? h("dl", { id: "event-panel" },
      h("dt", {}, "event"), h("dd", { id: "event-index" }, `${e.index} of ${last}`),
      h("dt", {}, "action"), h("dd", { id: "event-action" }, `${e.action}${e.success ? "" : " (failed)"}`),
      h("dt", {}, "cell"), h("dd", { id: "event-cell" }, `(row ${e.row}, col ${e.col})`),
      h("dt", {}, "health"), h("dd", { id: "event-health" }, fmt(health)),
      h("dt", {}, "energy"), h("dd", { id: "event-energy" }, fmt(energy)),
      h("dt", {}, "short-term reward"), h("dd", { id: "event-short" }, fmt(e.shortTermReward, 4)),
      h("dt", {}, "long-term reward"), h("dd", { id: "event-long" }, fmt(e.longTermReward, 4)))
      : h("p", { id: "event-panel" }, "this operation has no events"));
}

export async function viewPage(root) {
  const current = session.current;
  if (!current || !current.world) {
    root.replaceChildren(h("section", { class: "page" }, h("h1", {}, "Visualization"),
      h("p", {}, "Nothing loaded yet. ", h("a", { href: "#/" }, "Go home"), " to build or load a world.")));
    return;
  }
  const reg = await components();
  const world = current.world;
  if (view.layer && !world.layers[view.layer]) view.layer = null;
  if (view.anomaly && !anomalyKinds(world).includes(view.anomaly)) view.anomaly = null;
  if (view.cell && (view.cell[0] >= world.height || view.cell[1] >= world.width)) view.cell = null;
  const operation = current.operation;
  if (operation) view.event = Math.min(view.event, Math.max(operation.events.length - 1, 0));

  const display = h("div", { id: "display", class: "plot" });
  const internal = operation ? h("div", { id: "internal-map", class: "plot" }) : null;
  const legendSlot = h("div", { id: "legend-slot" });
  const logSlot = h("div", { id: "log-slot" });
  const toolbarSlot = h("div", {});

  const rerender = () => viewPage(root);
  const redraw = () => {
    let path = null, position = null;
    if (operation && operation.events.length) {
      const e = operation.events[view.event];
      path = [operation.start, ...operation.events.slice(0, view.event + 1).map((ev) => [ev.row, ev.col])];
      position = [e.row, e.col];
    }
    Plotly.react(display, displayTraces(world, path, position),
      { ...layout(world, operation ? "True world" : world.name), shapes: cellShape(view.cell) },
      { displayModeBar: false, responsive: true });
    if (internal) drawInternal(internal, world, current, path, position);
    legendSlot.replaceChildren(legendPanel(world, reg));
    if (operation) logSlot.replaceChildren(operationPanel(current, () => {
      const e = operation.events[view.event];
      if (e) view.cell = [e.row, e.col];
      redraw();
    }));
    toolbarSlot.replaceChildren(toolbar(world, redraw));
  };

  const plots = h("div", { class: operation ? "plots two" : "plots" }, display, internal);
  root.replaceChildren(h("section", { class: "page visualization", id: "visualization" },
    mainMenu(current, rerender),
    h("div", { class: "vis-grid" }, toolbarSlot, h("div", { class: "center" }, plots, logSlot), legendSlot)));
  if (operation && operation.events.length && !view.cell) {
    const e = operation.events[view.event];
    view.cell = [e.row, e.col];
  }
  redraw();
  display.on("plotly_click", (event) => {
    const point = event.points && event.points[0];
    if (!point) return;
    const r = Math.round(point.y), c = Math.round(point.x);
    if (r < 0 || c < 0 || r >= world.height || c >= world.width) return;
    view.cell = [r, c];
    redraw();
  });
}

function drawInternal(div, world, current, path, position) {
  const knowledge = current.knowledge;
  const element = view.layer && knowledge.first_known[view.layer] ? view.layer
    : knowledge.elements.includes("Elevation") ? "Elevation" : knowledge.elements[0];
  const traces = [];
  if (element) {
    const z = knownAt(knowledge, element, view.event, world);
    const colorscale = element === "Elevation" && view.layer !== "Elevation" ? GREY : GREEN;
    const [lo, hi] = layerRange(world.layers[element]);
    traces.push(heatmap(z, colorscale, `${element} (known)`, { zmin: lo, zmax: hi === lo ? lo + 1 : hi }));
  }
  if (path) {
    traces.push({ type: "scatter", mode: "lines", x: path.map((p) => p[1]), y: path.map((p) => p[0]),
                  line: { color: "#ff8c00", width: 2 }, hoverinfo: "skip" });
    traces.push({ type: "scatter", mode: "markers", x: [position[1]], y: [position[0]],
                  marker: { size: 13, color: "#1060ff", line: { color: "white", width: 2 } }, hoverinfo: "skip" });
  }
  const known = element ? knowledge.first_known[element].flat().filter((v) => v >= 0 && v <= view.event).length : 0;
  const share = element ? (100 * known / (world.height * world.width)).toFixed(1) : "0";
  Plotly.react(div, traces, { ...layout(world, `Internal map: ${element || "nothing sensed"}, ${share} % known`),
    plot_bgcolor: "#c8c8c8", shapes: cellShape(view.cell) }, { displayModeBar: false, responsive: true });
  div.dataset.knownCells = String(known);
}

export function resetEvent() { view.event = 0; view.cell = null; }
