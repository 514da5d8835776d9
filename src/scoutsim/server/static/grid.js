// A canvas heatmap of a grid world that pans and zooms.
//
// The image is the world at one pixel per cell, built by the caller when a layer
// changes (never on a pan); each frame draws only the part of it in view, scaled, then
// the agent's path, the agent and the selected cell on top. Views that share a Camera
// (the true world and the internal map) pan and zoom together.
//
// Pan: drag, or the arrow keys. Zoom: the wheel (about the cursor), + and − (buttons
// or keys, about the centre), from the whole world down to MIN_CELLS cells across.
// Fit (button, 0 or Home) shows the whole world again. A click selects a cell.

import { h } from "./api.js";

export const MIN_CELLS = 4; // the deepest zoom shows this many cells across the view
export const ZOOM_STEP = 1.5;
const PAN_SHARE = 0.1; // an arrow key pans by this share of the view
const CLICK_SLOP = 4; // px a press may move and still be a click
const GRID_LINES_FROM = 24; // px per cell from which cell borders are drawn

// the overlay's colours (tests/web/canvas.py mirrors them and the sizes below)
export const MARKS = { path: "#ff8c00", agent: "#1060ff", human: "#e6007e", ring: "#ffffff", outline: "#1d2024" };
// in px, at `scale` px per cell: the path's line and its outline (each side), its dots' radius (0: none)
export function pathSize(scale) {
  const width = Math.max(2, 0.16 * scale);
  return { width, edge: Math.max(1.5, 0.25 * width), dot: scale >= 8 ? Math.max(2.5, 0.6 * width) : 0 };
}
// A team's agents (sim/team.py): agent k's colour, its hue k golden angles (137.508°)
// round the wheel, saturation 85 %, lightness in three bands by k mod 3, so that no
// two of up to 64 agents share one (tests/web/canvas.py mirrors it)
export const AGENT_LIGHTNESS = [0.5, 0.38, 0.62];
export function agentColour(k) {
  const hue = (k * 137.508) % 360, s = 0.85, l = AGENT_LIGHTNESS[k % 3];
  const a = s * Math.min(l, 1 - l);
  const channel = (n) => { const t = (n + hue / 30) % 12; return l - a * Math.max(-1, Math.min(t - 3, 9 - t, 1)); };
  return "#" + [channel(0), channel(8), channel(4)].map((v) => Math.round(v * 255).toString(16).padStart(2, "0")).join("");
}
// the agent's disc, its white ring and dark edge
export function agentSize(scale) {
  return { radius: Math.max(5, 0.28 * scale), ring: Math.max(2, 0.05 * scale), edge: Math.max(1, 0.03 * scale) };
}
// the human's diamond (half its diagonal) and each of its two rings, white then dark
export function humanSize(scale) {
  return { radius: Math.max(7, 0.34 * scale), ring: Math.max(1.5, 0.05 * scale) };
}

export class Camera {
  // the centre of the view in cells (column, row: x, y) and px per cell
  constructor(height, width) {
    Object.assign(this, { height, width, cx: width / 2, cy: height / 2, scale: 0, fitted: true, views: new Set() });
  }

  fitScale(view) { return Math.min(view.cssWidth / this.width, view.cssHeight / this.height); }
  maxScale(view) { return Math.max(this.fitScale(view), Math.min(view.cssWidth, view.cssHeight) / MIN_CELLS); }

  fit(view) {
    Object.assign(this, { cx: this.width / 2, cy: this.height / 2, scale: this.fitScale(view), fitted: true });
    this.changed();
  }

  // zoom by `factor` keeping the cell under (px, py) of `view` where it is
  zoom(view, factor, px = view.cssWidth / 2, py = view.cssHeight / 2) {
    const scale = Math.min(this.maxScale(view), Math.max(this.fitScale(view), this.scale * factor));
    const [wx, wy] = view.toWorld(px, py);
    this.cx = wx - (px - view.cssWidth / 2) / scale;
    this.cy = wy - (py - view.cssHeight / 2) / scale;
    this.scale = scale;
    this.fitted = false;
    this.clamp();
    this.changed();
  }

  panBy(dxCells, dyCells) {
    this.cx += dxCells;
    this.cy += dyCells;
    this.fitted = false;
    this.clamp();
    this.changed();
  }

  centreOn(row, col, scale = this.scale) {
    Object.assign(this, { cx: col + 0.5, cy: row + 0.5, scale, fitted: false });
    this.clamp();
    this.changed();
  }

  clamp() { // the centre stays on the world
    this.cx = Math.min(this.width, Math.max(0, this.cx));
    this.cy = Math.min(this.height, Math.max(0, this.cy));
  }

  changed() { for (const view of this.views) view.draw(); }
}

export class GridView {
  constructor({ id, camera, title, describe, onSelect, background = "#ffffff", buttons = [] }) {
    Object.assign(this, { camera, describe, onSelect, background, image: null, overlay: {}, cssWidth: 0, cssHeight: 0 });
    this.canvas = h("canvas", { class: "grid-canvas", id: `${id}-canvas`, tabindex: "0",
      "aria-label": `${title}: drag or use the arrow keys to pan, the wheel or + and - to zoom` });
    this.title = h("div", { class: "grid-title", id: `${id}-title` }, title);
    this.readout = h("div", { class: "grid-readout", id: `${id}-readout` });
    this.hover = h("div", { class: "grid-hover", id: `${id}-hover` }, " ");
    const button = (suffix, label, tip, action) => h("button", { type: "button", class: "small", id: `${id}-${suffix}`,
      title: tip, onclick: () => { action(); this.canvas.focus(); } }, label);
    this.controls = h("div", { class: "grid-controls" },
      button("zoom-in", "+", "zoom in", () => camera.zoom(this, ZOOM_STEP)),
      button("zoom-out", "−", "zoom out", () => camera.zoom(this, 1 / ZOOM_STEP)),
      button("fit", "fit", "show the whole world", () => camera.fit(this)),
      ...buttons.map((b) => button(b.id, b.label, b.title, b.action)));
    this.box = h("div", { class: "grid-box" }, this.canvas);
    this.element = h("div", { class: "plot grid-view", id }, h("div", { class: "grid-head" }, this.title, this.controls),
      this.box, this.readout, this.hover); // the buttons above the grid, so that they hide none of it
    this.pending = false;
    camera.views.add(this);
    this.listen();
    new ResizeObserver(() => this.resize()).observe(this.box);
  }

  setTitle(text) { this.title.textContent = text; }
  setImage(source) { this.image = source; this.draw(); }
  setOverlay(overlay) { this.overlay = overlay; this.draw(); }
  detach() { this.camera.views.delete(this); }

  resize() {
    const { width, height } = this.box.getBoundingClientRect(); // CSS px, as pointer events measure them
    if (!width || !height) return;
    const dpr = window.devicePixelRatio || 1;
    this.canvas.width = Math.round(width * dpr);
    this.canvas.height = Math.round(height * dpr);
    Object.assign(this, { cssWidth: width, cssHeight: height, ratioX: this.canvas.width / width, ratioY: this.canvas.height / height });
    if (this.camera.fitted || !this.camera.scale) this.camera.fit(this);
    else { this.camera.scale = Math.min(this.camera.maxScale(this), Math.max(this.camera.fitScale(this), this.camera.scale)); this.draw(); }
  }

  // screen px (from the canvas's top left) <-> world cells (column, row as floats)
  toWorld(px, py) {
    const c = this.camera;
    return [c.cx + (px - this.cssWidth / 2) / c.scale, c.cy + (py - this.cssHeight / 2) / c.scale];
  }

  toScreen(x, y) {
    const c = this.camera;
    return [(x - c.cx) * c.scale + this.cssWidth / 2, (y - c.cy) * c.scale + this.cssHeight / 2];
  }

  cellAt(px, py) {
    const [x, y] = this.toWorld(px, py);
    const r = Math.floor(y), col = Math.floor(x);
    return r >= 0 && col >= 0 && r < this.camera.height && col < this.camera.width ? [r, col] : null;
  }

  // the rows and columns at least partly in view
  visible() {
    const [x0, y0] = this.toWorld(0, 0), [x1, y1] = this.toWorld(this.cssWidth, this.cssHeight);
    const { height, width } = this.camera;
    return { row0: Math.max(0, Math.floor(y0)), row1: Math.min(height, Math.ceil(y1)) - 1,
             col0: Math.max(0, Math.floor(x0)), col1: Math.min(width, Math.ceil(x1)) - 1 };
  }

  draw() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => { this.pending = false; this.render(); });
  }

  listen() {
    const canvas = this.canvas;
    let press = null;
    const local = (event) => { const r = canvas.getBoundingClientRect(); return [event.clientX - r.left, event.clientY - r.top]; };
    canvas.addEventListener("pointerdown", (event) => {
      if (event.button !== 0) return;
      canvas.setPointerCapture(event.pointerId);
      press = { at: local(event), last: local(event), moved: false };
      canvas.focus();
    });
    const drag = (at) => { // the world follows the pointer once it has moved more than a click may
      if (Math.hypot(at[0] - press.at[0], at[1] - press.at[1]) > CLICK_SLOP) press.moved = true;
      if (!press.moved) return;
      this.camera.panBy((press.last[0] - at[0]) / this.camera.scale, (press.last[1] - at[1]) / this.camera.scale);
      press.last = at;
    };
    canvas.addEventListener("pointermove", (event) => {
      const at = local(event);
      this.showHover(at);
      if (press) drag(at);
    });
    const release = (event) => {
      if (!press) return;
      if (event.type === "pointerup") drag(local(event)); // a last move the browser merged into the release
      const wasClick = !press.moved && event.type === "pointerup";
      press = null;
      if (!wasClick || !this.onSelect) return;
      const cell = this.cellAt(...local(event));
      if (cell) this.onSelect(cell);
    };
    canvas.addEventListener("pointerup", release);
    canvas.addEventListener("pointercancel", release);
    canvas.addEventListener("pointerleave", () => { this.hover.textContent = " "; });
    canvas.addEventListener("wheel", (event) => {
      event.preventDefault();
      const delta = event.deltaMode === 1 ? event.deltaY * 16 : event.deltaY;
      this.camera.zoom(this, Math.exp(-delta * 0.002), ...local(event));
    }, { passive: false });
    canvas.addEventListener("keydown", (event) => this.key(event));
  }

  key(event) {
    const c = this.camera;
    const stepX = Math.max(1, (PAN_SHARE * this.cssWidth) / c.scale), stepY = Math.max(1, (PAN_SHARE * this.cssHeight) / c.scale);
    const actions = {
      ArrowLeft: () => c.panBy(-stepX, 0), ArrowRight: () => c.panBy(stepX, 0),
      ArrowUp: () => c.panBy(0, -stepY), ArrowDown: () => c.panBy(0, stepY),
      "+": () => c.zoom(this, ZOOM_STEP), "=": () => c.zoom(this, ZOOM_STEP), "-": () => c.zoom(this, 1 / ZOOM_STEP),
      "0": () => c.fit(this), Home: () => c.fit(this),
    };
    const action = actions[event.key];
    if (!action || event.ctrlKey || event.metaKey || event.altKey) return;
    event.preventDefault();
    action();
  }

  showHover(at) {
    const cell = this.cellAt(...at);
    this.hover.textContent = cell && this.describe ? this.describe(cell) : " ";
  }

  render() {
    if (!this.cssWidth) return;
    const started = performance.now();
    const ctx = this.canvas.getContext("2d");
    const { scale, height, width } = this.camera;
    ctx.setTransform(this.ratioX, 0, 0, this.ratioY, 0, 0);
    ctx.fillStyle = "#eceef1";
    ctx.fillRect(0, 0, this.cssWidth, this.cssHeight);
    const { row0, row1, col0, col1 } = this.visible();
    const [left, top] = this.toScreen(col0, row0);
    const across = col1 - col0 + 1, down = row1 - row0 + 1;
    ctx.fillStyle = this.background;
    if (across > 0 && down > 0) ctx.fillRect(left, top, across * scale, down * scale);
    if (this.image && across > 0 && down > 0) {
      ctx.imageSmoothingEnabled = scale < 1; // average cells when shrinking; sharp cells when enlarging
      ctx.drawImage(this.image, col0, row0, across, down, left, top, across * scale, down * scale);
    }
    if (scale >= GRID_LINES_FROM) this.gridLines(ctx, row0, row1, col0, col1);
    ctx.strokeStyle = "#8a9099";
    ctx.lineWidth = 1;
    const [x0, y0] = this.toScreen(0, 0);
    ctx.strokeRect(x0, y0, width * scale, height * scale);
    this.drawOverlay(ctx);
    this.report({ row0, row1, col0, col1 }, performance.now() - started);
  }

  gridLines(ctx, row0, row1, col0, col1) {
    ctx.strokeStyle = "rgba(0,0,0,0.12)";
    ctx.lineWidth = 1;
    ctx.beginPath();
    const [xa, ya] = this.toScreen(col0, row0), [xb, yb] = this.toScreen(col1 + 1, row1 + 1);
    for (let c = col0; c <= col1 + 1; c++) { const x = this.toScreen(c, 0)[0]; ctx.moveTo(x, ya); ctx.lineTo(x, yb); }
    for (let r = row0; r <= row1 + 1; r++) { const y = this.toScreen(0, r)[1]; ctx.moveTo(xa, y); ctx.lineTo(xb, y); }
    ctx.stroke();
  }

  // Markers scale with the cell (a share of it, never under a floor in px) and each has
  // a dark outline, so that it reads over any layer's colour: the human a magenta diamond
  // in a white and a dark ring, the path an orange line (a dot on each cell from 8 px per
  // cell), the agent a blue disc in a white and a dark ring, drawn last.
  // A team (`agents`: [{path, position, colour}]) draws each agent's path, then every
  // agent's disc, in its own colour.
  drawOverlay(ctx) {
    const { path, position, cell, humans, agents } = this.overlay;
    const scale = this.camera.scale;
    const centre = ([r, c]) => this.toScreen(c + 0.5, r + 0.5);
    for (const human of humans || []) this.drawHuman(ctx, centre(human), scale);
    if (path && path.length) this.drawPath(ctx, path.map(centre), scale);
    for (const agent of agents || []) if (agent.path && agent.path.length) this.drawPath(ctx, agent.path.map(centre), scale, agent.colour);
    if (cell) {
      const [x, y] = this.toScreen(cell[1], cell[0]);
      const size = Math.max(scale, 10), pad = (size - scale) / 2;
      ctx.strokeStyle = MARKS.agent;
      ctx.lineWidth = 3;
      ctx.strokeRect(x - pad, y - pad, size, size);
    }
    if (position) this.drawAgent(ctx, centre(position), scale, MARKS.agent);
    for (const agent of agents || []) if (agent.position) this.drawAgent(ctx, centre(agent.position), scale, agent.colour);
  }

  drawAgent(ctx, [x, y], scale, fill) {
    const { radius, ring, edge } = agentSize(scale);
    for (const [colour, r] of [[MARKS.outline, radius + ring + edge], [MARKS.ring, radius + ring], [fill, radius]]) {
      ctx.beginPath();
      ctx.arc(x, y, r, 0, 2 * Math.PI);
      ctx.fillStyle = colour;
      ctx.fill();
    }
  }

  drawPath(ctx, points, scale, colour = MARKS.path) {
    const { width, edge, dot } = pathSize(scale);
    const stroke = (ink, lineWidth) => {
      ctx.strokeStyle = ink;
      ctx.lineWidth = lineWidth;
      ctx.lineJoin = "round";
      ctx.lineCap = "round";
      ctx.beginPath();
      points.forEach(([x, y], i) => { if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y); });
      ctx.stroke();
    };
    const dots = (ink, r) => {
      if (!dot) return;
      ctx.fillStyle = ink;
      for (const [x, y] of points) { ctx.beginPath(); ctx.arc(x, y, r, 0, 2 * Math.PI); ctx.fill(); }
    };
    stroke(MARKS.outline, width + 2 * edge); // every outline first, so none crosses the line
    dots(MARKS.outline, dot + edge);
    stroke(colour, width);
    dots(colour, dot);
  }

  drawHuman(ctx, [x, y], scale) {
    const { radius, ring } = humanSize(scale);
    for (const [colour, r] of [[MARKS.outline, radius + 2 * ring], [MARKS.ring, radius + ring], [MARKS.human, radius]]) {
      ctx.beginPath();
      ctx.moveTo(x, y - r); ctx.lineTo(x + r, y); ctx.lineTo(x, y + r); ctx.lineTo(x - r, y);
      ctx.closePath();
      ctx.fillStyle = colour;
      ctx.fill();
    }
  }

  // what the view shows, for people (the readout) and for scripts (data attributes)
  report({ row0, row1, col0, col1 }, ms) {
    const { scale, cx, cy } = this.camera;
    const zoom = scale >= 1 ? `${scale >= 10 ? scale.toFixed(0) : scale.toFixed(1)} px per cell`
      : `${(1 / scale).toFixed(1)} cells per px`;
    this.readout.textContent = `rows ${row0}–${row1}, columns ${col0}–${col1} · ${zoom}`;
    Object.assign(this.element.dataset, { row0, row1, col0, col1, scale: String(scale), cx: String(cx),
      cy: String(cy), drawMs: ms.toFixed(2), ready: this.image ? "true" : "false" });
  }
}
