// The SCOUt web UI: a hash-routed single page over the JSON API (no build step).

import { api, components, fmt, h, labelCells, labelled, session, showStatus, ApiError } from "./api.js";
import { formFromTemplate, formsPage } from "./forms.js";
import { resetEvent, viewPage } from "./view.js";

const root = document.getElementById("app");

function card(id, title, text, ...content) {
  return h("article", { class: "card", id }, h("h2", {}, title), h("p", { class: "muted" }, text), ...content);
}

function errorText(error) {
  return error instanceof ApiError ? error.message : String(error);
}

async function guarded(action) {
  try { await action(); } catch (error) { showStatus(errorText(error), "error"); }
}

// ---------- home (figure 3.9) ----------

async function homePage() {
  const reg = await components();
  const name = h("input", { type: "text", id: "random-name", value: "Random" });
  const height = h("input", { type: "number", id: "random-height", value: 16, min: 1, max: reg.limits.max_side });
  const width = h("input", { type: "number", id: "random-width", value: 16, min: 1, max: reg.limits.max_side });
  const seed = h("input", { type: "number", id: "random-seed", value: 0, min: 0 });
  const randomError = h("div", { class: "field-error", id: "random-error", role: "alert" });
  const random = () => guarded(async () => {
    randomError.textContent = "";
    try {
      const reply = await api("/api/worlds/random", { name: name.value, height: Number(height.value),
        width: Number(width.value), seed: Number(seed.value) });
      session.current = { world: reply.world, template: reply.template, seed: Number(seed.value), source: "random" };
      location.hash = "#/view";
    } catch (error) {
      if (error instanceof ApiError) randomError.textContent = error.message; else throw error;
    }
  });
  root.replaceChildren(h("section", { class: "page home", id: "home" },
    h("h1", {}, "SCOUt environment builder"),
    h("div", { class: "cards" },
      card("card-random", "Random environment", "Give a name and a size; the server picks everything else.",
        h("div", { class: "row" }, labelled("random-name", "name", name)),
        h("div", { class: "row" }, labelled("random-height", "height (cells)", height),
          labelled("random-width", "width (cells)", width), labelled("random-seed", "seed", seed)),
        h("div", { class: "row" }, h("button", { type: "button", class: "primary", id: "build-random", onclick: random }, "Generate")),
        randomError),
      card("card-custom", "Custom environment", "Step through the template forms: elements, terrain, anomalies, seeds.",
        h("a", { class: "button primary", href: "#/custom", id: "open-custom" }, "Open the forms")),
      card("card-load", "Load", "A built-in or saved template, or a saved world.",
        h("a", { class: "button", href: "#/load", id: "open-load" }, "Browse")),
      card("card-operation", "View an operation", "Step through the event log of a saved operation.",
        h("a", { class: "button", href: "#/operations", id: "open-operations" }, "Saved operations")),
      card("card-run", "Run an operation", "Pick a world, a goal, sensors and a controller, and watch it.",
        h("a", { class: "button", href: "#/run", id: "open-run" }, "Run")),
      card("card-results", "Experiment results", "Tables and plots of the experiments in the workspace.",
        h("a", { class: "button", href: "#/experiments", id: "open-experiments" }, "Results")))));
}

// ---------- load ----------

async function loadPage() {
  const [templates, worlds] = await Promise.all([api("/api/templates"), api("/api/worlds")]);
  const seedInput = h("input", { type: "number", id: "load-seed", value: 0, min: 0 });
  const buildFrom = (name) => guarded(async () => {
    const seed = Number(seedInput.value);
    const reply = await api("/api/worlds/build", { template: name, seed });
    session.current = { world: reply.world, template: reply.template, seed, source: "template", name };
    location.hash = "#/view";
  });
  const edit = (name) => guarded(async () => {
    await formFromTemplate(await api(`/api/templates/${encodeURIComponent(name)}`));
    location.hash = "#/custom/basics";
  });
  const openWorld = (name) => guarded(async () => {
    showStatus(`loading world ${name}…`);
    const world = await api(`/api/worlds/${encodeURIComponent(name)}`);
    session.current = { world, template: null, seed: world.seed, source: "saved", name };
    showStatus("");
    location.hash = "#/view";
  });
  root.replaceChildren(h("section", { class: "page", id: "load" }, h("h1", {}, "Load"),
    h("h2", {}, "Templates"), h("div", { class: "row" }, labelled("load-seed", "world seed (for Build)", seedInput)),
    h("table", { class: "list", id: "template-list" }, h("tbody", {}, templates.map((t) => h("tr", {},
      h("td", {}, t.name), h("td", { class: "muted" }, `${t.source}, ${t.summary.size || ""}`),
      h("td", {}, h("button", { type: "button", "data-build": t.name, onclick: () => buildFrom(t.name) }, "Build"),
        " ", h("button", { type: "button", "data-edit": t.name, onclick: () => edit(t.name) }, "Edit in forms")))))),
    h("h2", {}, "Saved worlds"),
    worlds.length ? h("table", { class: "list", id: "world-list" }, h("tbody", {}, worlds.map((w) => h("tr", {},
      h("td", {}, w.name), h("td", { class: "muted" }, `${w.summary.size || ""} ${w.summary.template ? `from ${w.summary.template}` : ""}`),
      h("td", {}, h("button", { type: "button", "data-open": w.name, onclick: () => openWorld(w.name) }, "Open"))))))
      : h("p", { class: "muted" }, "No saved worlds yet.")));
}

// ---------- operations ----------

async function openOperation(name) {
  showStatus(`loading operation ${name}…`);
  const [log, knowledge] = await Promise.all([api(`/api/operations/${encodeURIComponent(name)}`),
    api(`/api/operations/${encodeURIComponent(name)}/knowledge`)]);
  session.current = { world: log.world, template: null, seed: log.world.seed, source: "operation", name,
                      operation: log, knowledge };
  showStatus("");
  resetEvent();
}

async function operationsPage() {
  const items = await api("/api/operations");
  root.replaceChildren(h("section", { class: "page", id: "operations" }, h("h1", {}, "Saved operations"),
    items.length ? labelCells(h("table", { class: "list", id: "operation-list" },
      h("thead", {}, h("tr", {}, ["name", "template", "goal", "controller", "goal completion (%)", "actions", ""].map((c) => h("th", {}, c)))),
      h("tbody", {}, items.map((o) => h("tr", {}, h("td", {}, o.name), h("td", {}, o.summary.template ?? "–"),
        h("td", {}, o.summary.goal ?? ""), h("td", {}, o.summary.controller ?? ""),
        h("td", {}, fmt(o.summary.goal_completion, 1)), h("td", {}, fmt(o.summary.actions)),
        h("td", {}, h("a", { class: "button", href: `#/operation/${encodeURIComponent(o.name)}`, "data-open": o.name }, "View")))))))
      : h("p", { class: "muted" }, "No saved operations yet. ", h("a", { href: "#/run" }, "Run one"), " or save one with scout run --save NAME.")));
}

async function runPage() {
  const [reg, templates, worlds, memories] = await Promise.all([components(), api("/api/templates"),
    api("/api/worlds"), api("/api/memories")]);
  const source = h("select", { id: "run-source" },
    h("optgroup", { label: "templates" }, templates.map((t) => h("option", { value: `template:${t.name}` }, t.name))),
    worlds.length ? h("optgroup", { label: "saved worlds" }, worlds.map((w) => h("option", { value: `world:${w.name}` }, w.name))) : null);
  const seed = h("input", { type: "number", id: "run-seed", value: 0, min: 0 });
  const goal = h("select", { id: "run-goal" }, reg.goals.map((g) => h("option", { value: g.name }, g.name)));
  const controller = h("select", { id: "run-controller" },
    reg.controllers.filter((c) => c.served).map((c) => h("option", { value: c.name, title: c.description }, c.name)));
  const memory = h("select", { id: "run-memory" }, memories.filter((m) => m.kind === "memory").map((m) => h("option", { value: m.name }, m.name)));
  const memoryRow = h("div", { class: "row", hidden: true }, labelled("run-memory", "memory", memory,
    memories.some((m) => m.kind === "memory") ? null : h("span", { class: "help" }, "no memories yet: scout train --goal find-human --memory NAME (or scout memory add FILE) puts one where this server looks; then reload")));
  controller.addEventListener("change", () => { memoryRow.hidden = controller.value !== "scout"; });
  const sensors = reg.sensors.map((s) => {
    const box = h("input", { type: "checkbox", id: `run-sensor-${s.name}`, value: s.name });
    box.checked = true;
    return h("label", { class: "choice" }, box, ` ${s.name}`);
  });
  const maxActions = h("input", { type: "number", id: "run-max-actions", min: 1, max: reg.limits.max_operation_actions, placeholder: "no cap" });
  const rules = h("select", { id: "run-rules" },
    reg.rule_sets.profiles.map((p) => h("option", { value: p.name, title: p.description }, p.name)));
  const agents = h("input", { type: "number", id: "run-agents", value: 1, min: 1, max: reg.limits.max_agents });
  const communication = h("select", { id: "run-communication" },
    [["none", "none: each agent its own map"], ["full", "full: one shared map"], ["range", "range: within R cells"]]
      .map(([value, text]) => h("option", { value }, text)));
  const reach = h("input", { type: "number", id: "run-range", value: 3, min: 1, step: "any" });
  const reachRow = labelled("run-range", "range R (cells)", reach);
  reachRow.hidden = true;
  communication.addEventListener("change", () => { reachRow.hidden = communication.value !== "range"; });
  const saveName = h("input", { type: "text", id: "run-save", placeholder: "optional name to save it" });
  const errors = h("div", { class: "field-error", id: "run-error", role: "alert" });
  const run = () => guarded(async () => {
    errors.textContent = "";
    const [kind, name] = source.value.split(/:(.*)/s);
    const body = { seed: Number(seed.value), goal: goal.value, controller: controller.value,
      sensors: sensors.map((l) => l.querySelector("input")).filter((b) => b.checked).map((b) => b.value) };
    body[kind] = name;
    body.rules = rules.value;
    if (controller.value === "scout") body.memory = memory.value || null;
    if (maxActions.value) body.max_actions = Number(maxActions.value);
    if (saveName.value) body.save = saveName.value;
    if (Number(agents.value) !== 1 || communication.value !== "none") { // a team (docs/server.md "Teams")
      body.team = { agents: Number(agents.value),
        communication: communication.value === "range" ? `range:${reach.value}` : communication.value };
    }
    const button = document.getElementById("run-button");
    button.disabled = true;
    try {
      const reply = await api("/api/operations/run", body);
      session.current = { world: reply.log.world, template: null, seed: reply.log.world.seed, source: "operation",
                          name: reply.name, operation: reply.log, knowledge: reply.knowledge };
      resetEvent();
      location.hash = reply.name ? `#/operation/${encodeURIComponent(reply.name)}` : "#/operation";
    } catch (error) {
      if (error instanceof ApiError) errors.textContent = error.message; else throw error;
    } finally { button.disabled = false; }
  });
  root.replaceChildren(h("section", { class: "page", id: "run" }, h("h1", {}, "Run an operation"),
    h("div", { class: "row" }, labelled("run-source", "world", source), labelled("run-seed", "seed", seed)),
    h("div", { class: "row" }, labelled("run-goal", "goal", goal), labelled("run-controller", "controller", controller)),
    memoryRow, h("fieldset", { class: "checks", id: "run-sensors" }, h("legend", {}, "sensors"), sensors),
    h("div", { class: "row" }, labelled("run-max-actions", "max actions", maxActions), labelled("run-rules", "rules", rules)),
    h("div", { class: "row", id: "run-team" }, labelled("run-agents", "agents", agents),
      labelled("run-communication", "communication", communication), reachRow),
    h("div", { class: "row" }, labelled("run-save", "save as", saveName)),
    h("div", { class: "row" }, h("button", { type: "button", class: "primary", id: "run-button", onclick: run }, "Run")), errors));
}

// ---------- experiment results ----------

const MEASURES = ["goal_completion", "actions", "remaining_health", "remaining_energy"];
const LABELS = { goal_completion: "goal completion (%)", actions: "actions", remaining_health: "remaining health",
                 remaining_energy: "remaining energy" };

// a measure with its 95 % interval, "mean [low, high]", where the row carries one
function cell(r, c) {
  const ci = r[`${c}_ci95`];
  return ci ? `${fmt(r[c])} [${fmt(ci[0])}, ${fmt(ci[1])}]` : fmt(r[c]);
}

// column headers in words, not field names
const HEADERS = { ...LABELS, controller: "controller", template: "difficulty", operations: "operations",
  iteration: "iteration", memory_sars: "SARs in memory", generation: "generation", best_fitness: "best fitness",
  mean_fitness: "mean fitness", replicates: "replicates",
  ...Object.fromEntries(MEASURES.map((m) => [`difference_${m}`, `${LABELS[m]}: SCOUt − Random`])) };

function table(rows, columns, id) {
  return labelCells(h("table", { class: "results", id }, h("thead", {}, h("tr", {}, columns.map((c) => h("th", { "data-field": c }, HEADERS[c] || c.replaceAll("_", " "))))),
    h("tbody", {}, rows.map((r) => h("tr", {}, columns.map((c) => h("td", {}, cell(r, c))))))));
}

// an axis of iterations or generations: whole-number ticks, at most about ten of them
function wholeTicks(count) {
  return { tickmode: "linear", tick0: 0, dtick: Math.max(1, Math.ceil(count / 10)) };
}

function plotGrid(id) {
  return h("div", { class: "plot-grid", id }, MEASURES.map((m) => h("div", { class: "small-plot", id: `${id}-${m}` })));
}

async function experimentsPage() {
  const items = await api("/api/experiments");
  root.replaceChildren(h("section", { class: "page", id: "experiments" }, h("h1", {}, "Experiment results"),
    items.length ? labelCells(h("table", { class: "list", id: "experiment-list" },
      h("thead", {}, h("tr", {}, ["name", "kind", "status", "description", ""].map((c) => h("th", {}, c)))),
      h("tbody", {}, items.map((e) => h("tr", {}, h("td", {}, e.name), h("td", {}, e.kind), h("td", {}, e.status),
        h("td", { class: "muted" }, e.description),
        h("td", {}, h("a", { class: "button", href: `#/experiments/${encodeURIComponent(e.name)}`, "data-open": e.name }, "View")))))))
      : h("p", { class: "muted" }, "No experiments yet: scout experiment run NAME, scout evaluate or scout train fill the results store.")));
}

async function experimentPage(name) {
  const e = await api(`/api/experiments/${encodeURIComponent(name)}`);
  const parts = [h("h1", {}, e.name), h("p", { class: "muted" }, `${e.kind}, ${e.status}. ${e.spec.description || ""}`)];
  if (e.status === "interrupted") {
    parts.push(h("p", { id: "experiment-interrupted" }, "Interrupted: the process running it stopped before it finished. ",
      e.resume ? ["Run it again to carry on from the stored work: ", h("code", {}, e.resume)] : "Run its spec again to carry on."));
  }
  const draw = [];
  if (e.kind === "evaluate") {
    const columns = ["controller", "template", "operations", ...MEASURES];
    parts.push(h("p", { class: "muted" }, "Each measure: mean [95 % interval], a bootstrap over worlds (and training replicates)."),
      h("h2", {}, "Averages per difficulty"), table(e.table, columns, "experiment-table"),
      h("h2", {}, "Averaged over the difficulties"), table(e.overall, columns, "experiment-overall"), plotGrid("experiment-bars"));
    draw.push(() => {
      const controllers = [...new Set(e.table.map((r) => r.controller))];
      const templates = [...new Set(e.table.map((r) => r.template))];
      for (const m of MEASURES) {
        const at = (c, t) => e.table.find((r) => r.controller === c && r.template === t) || {};
        Plotly.newPlot(`experiment-bars-${m}`, controllers.map((c) => ({ type: "bar", name: c, x: templates,
          y: templates.map((t) => at(c, t)[m]),
          error_y: { type: "data", symmetric: false,
                     array: templates.map((t) => (at(c, t)[`${m}_ci95`] || [0, at(c, t)[m]])[1] - at(c, t)[m]),
                     arrayminus: templates.map((t) => at(c, t)[m] - (at(c, t)[`${m}_ci95`] || [at(c, t)[m]])[0]) } })),
          { title: { text: LABELS[m], font: { size: 13 } }, barmode: "group", margin: { t: 30, l: 40, r: 10, b: 30 } },
          { displayModeBar: false, responsive: true });
      }
    });
  } else if (e.kind === "train") {
    if (e.curves.length) {
      const reps = e.replicates || 1;
      const diff = MEASURES.map((m) => `difference_${m}`);
      // one replicate: no interval to show (cell() prints a column's _ci95 beside it)
      const mean = reps > 1 ? e.curves : e.curves.map((c) => Object.fromEntries(Object.entries(c).filter(([k]) => !k.endsWith("_ci95"))));
      parts.push(h("h2", {}, "Iteration tests: SCOUt − Random"),
        h("p", { class: "muted", id: "experiment-replicates" }, reps > 1
          ? `Mean over ${reps} training replicates (${Object.keys(e.replicate_curves).map((k) => `replicate ${k}`).join(", ")}), `
            + "each difference with its 95 % interval, a t interval over the replicates — the report's numbers."
          : "One training replicate."),
        plotGrid("experiment-curves"),
        table(mean, ["iteration", "replicates", "memory_sars", ...diff], "experiment-table"));
      if (reps > 1) {
        for (const [k, rows] of Object.entries(e.replicate_curves)) {
          parts.push(h("details", {}, h("summary", {}, `replicate ${k}`),
            table(rows, ["iteration", "memory_sars", ...diff], `experiment-replicate-${k}`)));
        }
      }
      draw.push(() => {
        for (const m of MEASURES) {
          const key = `difference_${m}`;
          const band = reps > 1 ? { type: "data", symmetric: false,
            array: e.curves.map((c) => c[`${key}_ci95`][1] - c[key]), arrayminus: e.curves.map((c) => c[key] - c[`${key}_ci95`][0]) } : undefined;
          Plotly.newPlot(`experiment-curves-${m}`, [{ type: "scatter", mode: "lines+markers", x: e.curves.map((c) => c.iteration),
            y: e.curves.map((c) => c[key]), error_y: band, name: reps > 1 ? `SCOUt − Random, mean of ${reps}` : "SCOUt − Random" }],
            { title: { text: `${LABELS[m]}: SCOUt − Random`, font: { size: 13 } }, margin: { t: 30, l: 40, r: 10, b: 30 },
              xaxis: { title: { text: "iterations" }, ...wholeTicks(e.curves.length) } }, { displayModeBar: false, responsive: true });
        }
      });
    } else parts.push(h("p", {}, "No iterations stored yet."));
  } else if (e.kind === "tune") {
    const history = (e.ga && e.ga.history) || [];
    parts.push(h("h2", {}, "GA fitness"), h("div", { class: "small-plot", id: "experiment-fitness" }),
      table(history, ["generation", "best_fitness", "mean_fitness"], "experiment-table"));
    draw.push(() => Plotly.newPlot("experiment-fitness", ["best_fitness", "mean_fitness"].map((k) => ({ type: "scatter",
      mode: "lines+markers", name: k.replace("_", " "), x: history.map((g) => g.generation), y: history.map((g) => g[k]) })),
      { margin: { t: 20, l: 40, r: 10, b: 30 }, xaxis: { title: { text: "generation" }, ...wholeTicks(history.length) } },
      { displayModeBar: false, responsive: true }));
  }
  if (e.status === "done") {
    parts.push(h("p", {}, h("a", { href: `/api/experiments/${encodeURIComponent(e.name)}/report`, target: "_blank",
      id: "experiment-report" }, "Full report (the thesis-style figures, as written by scout report)")));
  }
  root.replaceChildren(h("section", { class: "page", id: "experiment" }, h("p", {}, h("a", { href: "#/experiments" }, "← all experiments")), ...parts));
  draw.forEach((f) => f());
}

// ---------- router ----------

async function route() {
  const hash = decodeURIComponent(location.hash.replace(/^#\/?/, ""));
  const [page, ...rest] = hash.split("/");
  const arg = rest.join("/");
  document.body.dataset.page = page || "home";
  const status = document.getElementById("status");
  if (status.className === "error") { status.textContent = ""; status.className = ""; }
  try {
    if (!page) await homePage();
    else if (page === "custom") await formsPage(root, arg || undefined);
    else if (page === "load") await loadPage();
    else if (page === "view") await viewPage(root);
    else if (page === "operations") await operationsPage();
    else if (page === "operation") {
      if (arg && (!session.current || session.current.name !== arg || !session.current.operation)) await openOperation(arg);
      await viewPage(root);
    } else if (page === "run") await runPage();
    else if (page === "experiments") await (arg ? experimentPage(arg) : experimentsPage());
    else root.replaceChildren(h("section", { class: "page" }, h("h1", {}, "Not found"), h("a", { href: "#/" }, "Home")));
  } catch (error) {
    root.replaceChildren(h("section", { class: "page" }, h("h1", {}, "Something went wrong"),
      h("p", { class: "field-error", id: "page-error" }, errorText(error)), h("a", { href: "#/" }, "Home")));
  }
  document.body.dataset.ready = hash || "home";
}

// A fresh `scout serve` compiles the simulation kernels at start: say so until it is done.
async function watchWarmup() {
  let health;
  try { health = await api("/api/health"); } catch (_) { return; }
  if (health.status === "warming") {
    showStatus("Warming up: compiling the simulation kernel for this machine (once, up to about 15 s)…", "warming");
    setTimeout(watchWarmup, 2000);
  } else if (document.getElementById("status").className === "warming") {
    showStatus("Ready: the simulation kernel is compiled.", "info");
  }
}

window.addEventListener("hashchange", route);
route();
watchWarmup();
