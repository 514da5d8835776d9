// Visualization page (thesis 3.6.3) and operation log (3.6.3.5).
// The display is a canvas heatmap (grid.js) that pans and zooms over worlds up to
// 2048 × 2048 cells: elevation in grey (toggle), one element layer over it in its colour scale,
// one anomaly type in red, the selected cell outlined; with an operation, the agent's
// path so far and the agent (the human marked on the true world), and beside the true world the agent's internal map at
// the current event. Both views share one camera.
// A team's log (sim/team.py, docs/server.md "Teams") is replayed step by step: every
// agent in its own colour (grid.js agentColour), its path so far and its disc at its
// cell, its health, energy and actions in the legend, and the internal map drawn from
// the team's merged knowledge (the earliest step any agent knew each cell).

import { api, components, fmt, h, session, showStatus, ApiError } from "./api.js";
import { formFromTemplate } from "./forms.js";
import { agentColour, Camera, GridView } from "./grid.js";
import { knowledgeIndex, knownBy, knownColour, put, scaleGradient, UNKNOWN, WATER_LAYER, worldImage, worldLayers } from "./layers.js";

// display options survive moving between worlds and pages
const view = { elevation: true, layer: null, anomaly: null, cell: null, event: 0, follow: false };
let camera = null; // kept while the same world is shown, so pan and zoom survive a re-render
let shown = null; // the display's image: {world, key, canvas}

function anomalyKinds(world) {
  return [...new Set(world.anomalies.map((a) => a.anomaly))];
}

function units(reg) {
  return Object.fromEntries(reg.elements.map((e) => [e.name, e.unit]));
}

// the true world's image, rebuilt only when what it shows changes (never on a pan)
function displayImage(world, layers, element) {
  const key = `${view.elevation}|${view.layer}|${view.anomaly}`;
  if (!shown || shown.world !== world || shown.key !== key) {
    const started = performance.now();
    const canvas = h("canvas", { width: world.width, height: world.height });
    canvas.getContext("2d").putImageData(worldImage(world, layers, view), 0, 0);
    shown = { world, key, canvas };
    element.dataset.imageMs = (performance.now() - started).toFixed(1);
    element.dataset.layers = [view.elevation && layers.Elevation ? "Elevation" : null, view.layer].filter(Boolean).join(",");
    element.dataset.anomaly = view.anomaly || "";
  }
  return shown.canvas;
}

// an opaque colour as one little-endian RGBA word (the byte order of every browser's hardware)
function packed([r, g, b]) { return (255 << 24 | b << 16 | g << 8 | r) >>> 0; }

// The internal map at any event: unknown cells grey, known ones coloured. Moving
// from one event to another repaints only the cells revealed in between.
function internalMap(world, layers, knowledge) {
  const index = knowledgeIndex(knowledge, world.width);
  const canvas = h("canvas", { width: world.width, height: world.height });
  const ctx = canvas.getContext("2d");
  const image = ctx.createImageData(world.width, world.height);
  let key = null, at = -1, colour = null;
  return {
    canvas,
    show(element, asElevation, event) {
      const known = index[element];
      if (key !== `${element}|${asElevation}`) {
        key = `${element}|${asElevation}`;
        colour = knownColour(layers[element], asElevation, element);
        new Uint32Array(image.data.buffer).fill(packed(UNKNOWN));
        at = -1;
        ctx.putImageData(image, 0, 0);
      }
      const from = knownBy(known.events, Math.min(at, event)), to = knownBy(known.events, Math.max(at, event));
      let r0 = Infinity, r1 = -1, c0 = Infinity, c1 = -1;
      for (let i = from; i < to; i++) {
        const cell = known.cells[i], r = Math.floor(cell / world.width), c = cell % world.width;
        put(image.data, cell, event > at ? colour(cell) : UNKNOWN);
        r0 = Math.min(r0, r); r1 = Math.max(r1, r); c0 = Math.min(c0, c); c1 = Math.max(c1, c);
      }
      if (r1 >= 0) ctx.putImageData(image, 0, 0, c0, r0, c1 - c0 + 1, r1 - r0 + 1);
      at = event;
      return knownBy(known.events, event);
    },
  };
}

// what the marks over the grid mean, drawn as the canvas draws them (style.css .mark)
function marksPart(world, operation, team) {
  const item = (kind, text) => h("li", {}, h("span", { class: `mark ${kind}`, "aria-hidden": "true" }), text);
  const marks = team ? item("agent team-agent", "each agent at this step and its path so far, in its colour (Agents below)")
    : operation ? [item("path", "the agent's path so far"), item("agent", "the agent at this event")] : null;
  return h("section", { id: "legend-marks" }, h("h3", {}, "Marks"), h("ul", { class: "marks" },
    world.anomalies.some((a) => a.anomaly === "Human") ? item("human", "the human (on the true world)") : null,
    marks, item("cell", "the selected cell")));
}

// ---------- teams ----------

// a team log's agents, each with its colour; null for a single agent's log
export function teamOf(operation) {
  if (!operation || !operation.team || !Array.isArray(operation.agents)) return null;
  return operation.agents.map((a, k) => ({ index: k, start: a.start, events: a.events, end: a.end, colour: agentColour(k) }));
}

// the replay's last index: the last event, or a team's last step
function lastIndex(operation, team) {
  if (!operation) return 0;
  return team ? Math.max(0, ...team.map((a) => a.events.length)) - 1 : operation.events.length - 1;
}

const OUT = ["health", "energy"]; // an agent's own end: it stays on its cell and acts no more

// agent `a` at step `step`: its path so far, its cell, its vitals, whether it is out
function agentAt(a, step) {
  const shown = Math.min(step, a.events.length - 1);
  const path = [a.start];
  for (let i = 0; i <= shown; i++) path.push([a.events[i].row, a.events[i].col]);
  const e = shown >= 0 ? a.events[shown] : null;
  return { path, position: path[path.length - 1], colour: a.colour, actions: shown + 1,
    health: e ? e.state.health + e.healthChange : null, energy: e ? e.state.energyLevel + e.energyChange : null,
    out: a.end && OUT.includes(a.end.reason) && step >= a.events.length - 1 ? a.end.reason : null, event: e };
}

// the team's agents at the current step, as the legend lists them
function agentsPart(team) {
  const rows = team.map((a) => {
    const at = agentAt(a, view.event);
    const [r, c] = at.position;
    return h("tr", { "data-agent": String(a.index), "data-colour": a.colour },
      h("td", {}, h("span", { class: "mark agent", style: `background: ${a.colour}`, "aria-hidden": "true" })),
      h("td", {}, `agent ${a.index}`), h("td", { "data-field": "cell" }, `(${r}, ${c})`),
      h("td", { "data-field": "health" }, fmt(at.health)), h("td", { "data-field": "energy" }, fmt(at.energy)),
      h("td", { "data-field": "actions" }, String(at.actions)),
      h("td", { "data-field": "status", class: "muted" }, at.out ? `out (${at.out})` : at.event ? at.event.action : ""));
  });
  return h("section", { id: "legend-agents" }, h("h3", {}, `Agents at step ${view.event}`),
    h("table", { class: "agents", id: "team-agents" },
      h("thead", {}, h("tr", {}, ["", "agent", "cell", "health", "energy", "actions", "last action"].map((t) => h("th", {}, t)))),
      h("tbody", {}, rows)));
}

// how a team operation ended, in words
export function teamEndInWords(operation) {
  const summary = operation.summary;
  const steps = `${summary.steps} step${summary.steps === 1 ? "" : "s"}`;
  const work = ` (${summary.actions} actions by ${operation.agents.length} agents)`;
  switch (summary.end_reason) {
    case "goal": return operation.goal === "find-human"
      ? `The team found the human after ${steps}${summary.found_by !== null && summary.found_by !== undefined ? `: agent ${summary.found_by} reached it` : ""}${work}.`
      : `The team mapped all the water after ${steps}${work}.`;
    case "out": return `Every agent was out (health or energy) after ${steps}${work}.`;
    case "action-cap": return `The operation stopped at its cap of ${steps}${work}.`;
    default: return `The operation ended (${summary.end_reason}) after ${steps}${work}.`;
  }
}

function teamPanel(current, update, team) {
  const operation = current.operation;
  const last = lastIndex(operation, team);
  const step = (delta) => { view.event = Math.max(0, Math.min(last, view.event + delta)); update(); };
  const button = (id, label, delta, title) => h("button", { type: "button", id, title, onclick: () => step(delta) }, label);
  const follow = h("input", { type: "checkbox", id: "follow-agent" });
  follow.checked = view.follow;
  follow.addEventListener("change", () => { view.follow = follow.checked; update(); });
  const info = operation.team;
  const talk = info.communication + (info.budget ? `, ${info.budget} cells a step` : "");
  return h("section", { class: "operation-log", id: "operation-log" },
    h("h3", {}, "Team operation log"),
    h("p", { class: "muted" }, `${operation.goal} by ${team.length} agents (${operation.controller}), communication ${talk}, `
      + `seed ${operation.seed}, sensors ${operation.sensors.join(", ")} · team goal completion ${fmt(operation.summary.goal_completion, 1)}\u00a0%`),
    h("p", { id: "operation-end" }, teamEndInWords(operation)),
    h("div", { class: "buttons" }, button("event-back-10", "<<<", -10, "back 10 steps"), button("event-back-1", "<", -1, "back 1 step"),
      button("event-forward-1", ">", 1, "forward 1 step"), button("event-forward-10", ">>>", 10, "forward 10 steps"),
      h("label", { class: "choice" }, follow, " keep agent 0 in view")),
    h("dl", { id: "event-panel" }, h("dt", {}, "step"), h("dd", { id: "event-index" }, `${view.event} of ${last}`),
      h("dt", {}, "agents"), h("dd", { id: "team-size" }, String(team.length)),
      h("dt", {}, "coverage"), h("dd", { id: "team-coverage" }, `${fmt(operation.summary.coverage, 1)}\u00a0% at the end`)));
}

function legendPanel(world, layers, reg, operation, team) {
  const unit = units(reg);
  const elevation = layers.Elevation;
  const value = (name, [r, c]) => layers[name].values[r * world.width + c];
  const worldPart = h("section", { id: "legend-world" }, h("h3", {}, "Environment"),
    h("dl", {}, h("dt", {}, "name"), h("dd", { id: "legend-name" }, world.name),
      h("dt", {}, "size"), h("dd", { id: "legend-size" }, `${world.height} × ${world.width} cells, ${fmt(world.scale)} ft per cell`),
      h("dt", {}, "elevation"), h("dd", { id: "legend-elevation" },
        elevation ? `min ${fmt(elevation.min)} ft, max ${fmt(elevation.max)} ft` : "no elevation layer"),
      world.template ? [h("dt", {}, "template"), h("dd", {}, `${world.template} (seed ${world.seed})`)] : null));
  let layerPart;
  if (view.layer && layers[view.layer]) {
    const { min, max } = layers[view.layer];
    const here = view.cell ? value(view.layer, view.cell) : null;
    const scaleLabel = view.layer === WATER_LAYER ? "dry (no colour), then shallow → deep" : "lowest → highest";
    layerPart = h("section", { id: "legend-layer" }, h("h3", {}, `Layer: ${view.layer}`),
      h("div", { class: "scale", id: "legend-scale", style: `background: ${scaleGradient(view.layer)}`,
        title: scaleLabel, role: "img", "aria-label": `colour scale of ${view.layer}: ${scaleLabel}` }),
      h("div", { class: "scale-ends" }, h("span", {}, `${fmt(view.layer === WATER_LAYER ? 0 : min)} ${unit[view.layer] || ""}`),
        h("span", {}, scaleLabel), h("span", {}, `${fmt(max)} ${unit[view.layer] || ""}`)),
      h("dl", {}, h("dt", {}, "min"), h("dd", { id: "legend-layer-min" }, `${fmt(min)} ${unit[view.layer] || ""}`),
        h("dt", {}, "max"), h("dd", { id: "legend-layer-max" }, `${fmt(max)} ${unit[view.layer] || ""}`),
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
      h("dl", { id: "legend-cell-values" }, Object.keys(layers).flatMap((name) => [
        h("dt", {}, name), h("dd", { "data-element": name }, `${fmt(value(name, view.cell), 3)} ${unit[name] || ""}`)])),
      inAnomaly.length ? h("p", { id: "legend-cell-anomaly" }, `anomaly: ${inAnomaly.join(", ")}`) : null);
  } else {
    cellPart = h("section", { id: "legend-cell" }, h("h3", {}, "Cell"), h("p", { class: "muted" }, "click a cell to select it"));
  }
  return h("aside", { class: "legend", id: "legend" }, worldPart, marksPart(world, operation, team),
    team ? agentsPart(team) : null, layerPart, cellPart);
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
      kinds.map((kind) => radio("anomaly", kind, kind, view.anomaly === kind))),
    h("section", { class: "help" }, h("h3", {}, "Moving around"),
      "Drag or use the arrow keys to pan; the wheel zooms about the cursor, + and − about the centre, fit (or 0) shows the whole world. Click a cell to select it."));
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
    h("span", { class: "save-group" }, h("label", { for: "save-name" }, "save as"), nameInput, h("label", { class: "choice" }, force, " replace"),
      h("button", { type: "button", id: "menu-save-template", disabled: !current.template, onclick: () => save("template") }, "Save template"),
      h("button", { type: "button", id: "menu-save-world", onclick: () => save("world") }, "Save world")));
}

// how the operation ended, in words: where, and why (the water that drowned the agent)
export function endInWords(operation, world, layers) {
  const summary = operation.summary;
  const events = operation.events;
  const e = events[events.length - 1];
  const where = e ? ` at row ${e.row}, col ${e.col}` : "";
  const actions = `${summary.actions} action${summary.actions === 1 ? "" : "s"}`;
  switch (summary.end_reason) {
    case "health": {
      const water = e && layers["Water Depth"] ? layers["Water Depth"].values[e.row * world.width + e.col] : 0;
      return water > 0
        ? `The agent drowned in ${fmt(water, 1)} ft of water${where} after ${actions}.`
        : `The agent lost the last of its health${where} after ${actions}.`;
    }
    case "energy": return `The agent ran out of energy${where} after ${actions}.`;
    case "goal": return operation.goal === "find-human"
      ? `The agent found the human${where} after ${actions}.`
      : `The agent mapped all the water after ${actions}, ending${where}.`;
    case "action-cap": return `The operation stopped at its cap of ${actions}${where}.`;
    default: return `The operation ended (${summary.end_reason})${where} after ${actions}.`;
  }
}

function operationPanel(current, update, layers) {
  const events = current.operation.events;
  const last = events.length - 1;
  const step = (delta) => { view.event = Math.max(0, Math.min(last, view.event + delta)); update(); };
  const button = (id, label, delta, title) => h("button", { type: "button", id, title, onclick: () => step(delta) }, label);
  const follow = h("input", { type: "checkbox", id: "follow-agent" });
  follow.checked = view.follow;
  follow.addEventListener("change", () => { view.follow = follow.checked; update(); });
  const e = events[view.event];
  const health = e ? e.state.health + e.healthChange : null;
  const energy = e ? e.state.energyLevel + e.energyChange : null;
  const summary = current.operation.summary;
  return h("section", { class: "operation-log", id: "operation-log" },
    h("h3", {}, "Operation log"),
    h("p", { class: "muted" }, `${current.operation.goal} by ${current.operation.controller}, seed ${current.operation.seed}, `
      + `sensors ${current.operation.sensors.join(", ")} · goal completion ${fmt(summary.goal_completion, 1)}\u00a0%`),
    h("p", { id: "operation-end" }, endInWords(current.operation, current.world, layers)),
    h("div", { class: "buttons" }, button("event-back-10", "<<<", -10, "back 10 events"), button("event-back-1", "<", -1, "back 1 event"),
      button("event-forward-1", ">", 1, "forward 1 event"), button("event-forward-10", ">>>", 10, "forward 10 events"),
      h("label", { class: "choice" }, follow, " keep the agent in view")),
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

// the path so far (start, then each event's cell) and the agent's cell at the current event
function agentPath(operation) {
  if (!operation || !operation.events.length) return { path: null, position: null };
  const events = operation.events;
  const path = [operation.start];
  for (let i = 0; i <= view.event; i++) path.push([events[i].row, events[i].col]);
  return { path, position: path[path.length - 1] };
}

function keepInView(grid, [row, col]) {
  const { row0, row1, col0, col1 } = grid.visible();
  const marginR = Math.floor((row1 - row0) / 10), marginC = Math.floor((col1 - col0) / 10);
  if (row < row0 + marginR || row > row1 - marginR || col < col0 + marginC || col > col1 - marginC) camera.centreOn(row, col);
}

function describer(world, layers, reg, internal) {
  const unit = units(reg);
  return ([r, c]) => {
    const name = view.layer || (layers.Elevation ? "Elevation" : Object.keys(layers)[0]);
    const i = r * world.width + c;
    if (internal && !internal.isKnown(name, i)) return `row ${r}, col ${c}: ${name} not known yet`;
    return `row ${r}, col ${c}: ${name} ${fmt(layers[name].values[i], 3)} ${unit[name] || ""}`;
  };
}

export async function viewPage(root) {
  const current = session.current;
  if (!current || !current.world) {
    root.replaceChildren(h("section", { class: "page" }, h("h1", {}, "Visualization"),
      h("p", {}, "Nothing loaded yet. ", h("a", { href: "#/" }, "Go home"), " to build or load a world.")));
    return;
  }
  const world = current.world;
  root.replaceChildren(h("section", { class: "page", id: "view-loading" },
    h("p", { class: "muted" }, `Loading the ${world.height} × ${world.width} world…`)));
  const started = performance.now();
  const [reg, layers] = await Promise.all([components(), worldLayers(world)]);
  const decodeMs = performance.now() - started;
  if (session.current !== current) return; // the user moved on while it decoded
  if (view.layer && !layers[view.layer]) view.layer = null;
  if (view.anomaly && !anomalyKinds(world).includes(view.anomaly)) view.anomaly = null;
  if (view.cell && (view.cell[0] >= world.height || view.cell[1] >= world.width)) view.cell = null;
  const operation = current.operation;
  const team = teamOf(operation);
  if (operation) view.event = Math.min(view.event, Math.max(lastIndex(operation, team), 0));
  if (!camera || camera.world !== world) { camera = new Camera(world.height, world.width); camera.world = world; }
  camera.views.clear();

  const humans = world.anomalies.filter((a) => a.anomaly === "Human").flatMap((a) => a.cells); // marked on the true world
  const select = (cell) => { view.cell = cell; redraw(); };
  const marks = () => (team ? { agents: team.map((a) => agentAt(a, view.event)) } : agentPath(operation));
  const lead = () => (team ? agentAt(team[0], view.event).position : agentPath(operation).position);
  const centreOnAgent = () => { const position = lead(); if (position) camera.centreOn(...position, Math.max(camera.scale, 8)); };
  const replay = operation && current.knowledge ? replayMap(world, layers, current.knowledge) : null;
  const display = new GridView({ id: "display", camera, title: operation ? "True world" : world.name,
    describe: describer(world, layers, reg, null), onSelect: select,
    buttons: operation ? [{ id: "agent", label: "agent", title: team ? "centre on agent 0" : "centre on the agent", action: centreOnAgent }] : [] });
  const internal = replay ? new GridView({ id: "internal-map", camera, title: team ? "Team's map" : "Internal map", background: "rgb(200,200,200)",
    describe: describer(world, layers, reg, replay), onSelect: select }) : null;
  display.element.dataset.decodeMs = decodeMs.toFixed(1);
  const legendSlot = h("div", { id: "legend-slot" });
  const logSlot = h("div", { id: "log-slot" });
  const toolbarSlot = h("div", {});

  const redraw = () => {
    const overlay = marks();
    display.setImage(displayImage(world, layers, display.element));
    display.setOverlay({ ...overlay, cell: view.cell, humans });
    if (internal) replay.draw(internal, overlay);
    legendSlot.replaceChildren(legendPanel(world, layers, reg, operation, team));
    if (team) logSlot.replaceChildren(teamPanel(current, () => {
      if (view.follow) keepInView(display, lead());
      redraw();
    }, team));
    else if (operation) logSlot.replaceChildren(operationPanel(current, () => {
      const e = operation.events[view.event];
      if (e) view.cell = [e.row, e.col];
      if (e && view.follow) keepInView(display, [e.row, e.col]);
      redraw();
    }, layers));
    toolbarSlot.replaceChildren(toolbar(world, redraw));
  };

  const plots = h("div", { class: internal ? "plots two" : "plots" }, display.element, internal ? internal.element : null);
  root.replaceChildren(h("section", { class: "page visualization", id: "visualization" },
    mainMenu(current, () => viewPage(root)),
    h("div", { class: "vis-grid" }, toolbarSlot, h("div", { class: "center" }, plots, logSlot), legendSlot)));
  if (operation && !team && operation.events.length && !view.cell) {
    const e = operation.events[view.event];
    view.cell = [e.row, e.col];
  }
  redraw();
}

// the internal map's view: the current layer, or Elevation when no layer is chosen
function replayMap(world, layers, knowledge) {
  const map = internalMap(world, layers, knowledge);
  const index = knowledgeIndex(knowledge, world.width);
  const chosen = () => (view.layer && index[view.layer] ? view.layer
    : knowledge.elements.includes("Elevation") ? "Elevation" : knowledge.elements[0]);
  const firstKnown = {}; // element -> Int32Array of the event that revealed each cell (-1: never), on demand
  return {
    isKnown(name, i) {
      if (!index[name]) return false;
      if (!firstKnown[name]) {
        const first = new Int32Array(world.height * world.width).fill(-1);
        index[name].cells.forEach((cell, k) => { first[cell] = index[name].events[k]; });
        firstKnown[name] = first;
      }
      return firstKnown[name][i] >= 0 && firstKnown[name][i] <= view.event;
    },
    draw(grid, overlay) {
      const element = chosen();
      let known = 0;
      if (element) known = map.show(element, element === "Elevation" && view.layer !== "Elevation", view.event);
      const share = 100 * known / (world.height * world.width);
      grid.setTitle(`${knowledge.agents ? "Team's map" : "Internal map"}: ${element || "nothing sensed"}, ${known} cells known `
        + `(${share.toFixed(share > 0 && share < 0.1 ? 3 : 1)} %)`);
      grid.element.dataset.knownCells = String(known);
      grid.element.dataset.element = element || "";
      grid.setImage(element ? map.canvas : null);
      grid.setOverlay({ ...overlay, cell: view.cell });
    },
  };
}

export function resetEvent() { view.event = 0; view.cell = null; }
