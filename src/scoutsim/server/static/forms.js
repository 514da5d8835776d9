// Template forms (thesis 3.6.2): generated from the registry's JSON Schemas, so a
// newly registered element, seed, modification or anomaly appears with no change here.
// The form state lives in `form` (and sessionStorage), so it survives moving between
// pages, visiting the visualization and reloading the page.

import { api, components, h, labelled, schema, session, showStatus, ApiError } from "./api.js";

const STORE_KEY = "scout.form.v1";
const REQUIRED_ELEMENTS = ["Elevation"]; // thesis 3.6.2: always present (movement reads it)

export let form = loadForm();

function freshForm() {
  return { basics: { name: "Custom", height: 16, width: 16, scale: 10 }, elements: ["Elevation"],
           seeds: {}, modifications: [], anomalies: [], seed: 0, step: "basics" };
}

function loadForm() {
  try {
    const saved = JSON.parse(sessionStorage.getItem(STORE_KEY));
    if (saved && saved.basics && Array.isArray(saved.elements)) return saved;
  } catch (_) { /* a broken entry is replaced */ }
  return freshForm();
}

export function saveForm() {
  sessionStorage.setItem(STORE_KEY, JSON.stringify(form));
}

export function resetForm() {
  form = freshForm();
  saveForm();
}

// ---------- schema helpers ----------

function numericBranch(prop) {
  if (prop.anyOf) {
    const plain = prop.anyOf.find((b) => b.type === "number" || b.type === "integer");
    if (plain) return plain;
    const wrapped = prop.anyOf.find((b) => b.type === "object" && b.properties && b.properties.value);
    if (wrapped) return wrapped.properties.value;
  }
  return prop;
}

// The field that names a component's type ("terrain-modification", "anomaly").
export function tagOf(componentSchema) {
  for (const [key, prop] of Object.entries(componentSchema.properties || {})) {
    if (prop.const !== undefined) return [key, prop.const];
  }
  return [null, null];
}

function parameterProps(componentSchema) {
  return Object.entries(componentSchema.properties || {}).filter(([, prop]) => prop.const === undefined);
}

function plainValue(value) {
  return value && typeof value === "object" && "value" in value ? value.value : value;
}

function defaultsOf(componentSchema) {
  const values = {};
  for (const [key, prop] of parameterProps(componentSchema)) {
    if (prop.default !== undefined) values[key] = plainValue(prop.default);
  }
  return values;
}

// ---------- field checks ----------

export function checkValue(prop, raw, required = true) {
  const rule = numericBranch(prop);
  const type = rule.type || prop.type;
  if (type === "boolean") return { value: !!raw };
  if (type === "number" || type === "integer") {
    if (raw === "" || raw === null || raw === undefined) {
      return required ? { error: "enter a number" } : { value: undefined };
    }
    const value = Number(raw);
    if (!Number.isFinite(value)) return { error: "must be a number" };
    if (type === "integer" && !Number.isInteger(value)) return { error: "must be a whole number" };
    if (rule.minimum !== undefined && value < rule.minimum) return { error: `must be at least ${rule.minimum}` };
    if (rule.maximum !== undefined && value > rule.maximum) return { error: `must be at most ${rule.maximum}` };
    if (rule.exclusiveMinimum !== undefined && value <= rule.exclusiveMinimum) {
      return { error: `must be more than ${rule.exclusiveMinimum}` };
    }
    if (rule.exclusiveMaximum !== undefined && value >= rule.exclusiveMaximum) {
      return { error: `must be less than ${rule.exclusiveMaximum}` };
    }
    return { value };
  }
  const text = raw === undefined || raw === null ? "" : String(raw);
  if (required && text === "") return { error: "required" };
  if (rule.minLength !== undefined && text.length < rule.minLength) return { error: `at least ${rule.minLength} characters` };
  if (rule.maxLength !== undefined && text.length > rule.maxLength) return { error: `at most ${rule.maxLength} characters` };
  if (rule.enum && !rule.enum.includes(text)) return { error: `one of ${rule.enum.join(", ")}` };
  if (rule.pattern && !new RegExp(rule.pattern).test(text)) return { error: "has characters that are not allowed" };
  return { value: text };
}

function rangeText(prop) {
  const rule = numericBranch(prop);
  const parts = [];
  if (rule.minimum !== undefined) parts.push(`≥ ${rule.minimum}`);
  if (rule.exclusiveMinimum !== undefined) parts.push(`> ${rule.exclusiveMinimum}`);
  if (rule.maximum !== undefined) parts.push(`≤ ${rule.maximum}`);
  if (rule.exclusiveMaximum !== undefined) parts.push(`< ${rule.exclusiveMaximum}`);
  return parts.join(", ");
}

// One labelled input for a schema property; `values[key]` holds its value.
function field(idPrefix, key, prop, values, onChange) {
  const rule = numericBranch(prop);
  const type = rule.type || prop.type;
  const id = `${idPrefix}-${key}`.replace(/[^A-Za-z0-9_-]/g, "_");
  const unit = prop["x-unit"] ? ` (${prop["x-unit"]})` : "";
  const help = [prop.description, rangeText(prop)].filter(Boolean).join(" · ");
  const error = h("div", { class: "field-error", id: `${id}-error`, "data-error-for": key, role: "alert" });
  let input;
  if (type === "boolean") {
    input = h("input", { type: "checkbox", id, name: key });
    input.checked = !!values[key];
  } else if (rule.enum) {
    input = h("select", { id, name: key }, rule.enum.map((v) => h("option", { value: v, text: v })));
    input.value = values[key] ?? rule.enum[0];
  } else {
    const numeric = type === "number" || type === "integer";
    input = h("input", { type: numeric ? "number" : "text", id, name: key, step: numeric ? "any" : undefined,
                         "aria-describedby": `${id}-error` });
    input.value = values[key] ?? "";
  }
  const validate = () => {
    const raw = type === "boolean" ? input.checked : input.value;
    const result = checkValue(prop, raw);
    error.textContent = result.error || "";
    input.setAttribute("aria-invalid", result.error ? "true" : "false");
    input.closest(".field")?.classList.toggle("invalid", !!result.error);
    if (!result.error) { values[key] = result.value; onChange(); }
    return !result.error;
  };
  input.addEventListener("input", validate);
  input.addEventListener("change", validate);
  const wrapper = h("div", { class: "field", "data-field": key },
    h("label", { for: id }, `${prop.title || key}${unit}`), input,
    help ? h("div", { class: "help" }, help) : null, error);
  wrapper.validate = validate;
  return wrapper;
}

function fieldset(idPrefix, componentSchema, values, onChange) {
  const fields = parameterProps(componentSchema).map(([key, prop]) => field(idPrefix, key, prop, values, onChange));
  const box = h("div", { class: "fields" }, fields);
  box.validate = () => fields.map((f) => f.validate()).every(Boolean);
  return box;
}

// ---------- steps ----------

async function steps() {
  const reg = await components();
  const list = [
    { id: "basics", title: "Environment" },
    { id: "elements", title: "Element types" },
    { id: "modifications", title: "Terrain modifications" },
    { id: "anomalies", title: "Anomalies" },
  ];
  for (const element of form.elements) {
    const seed = reg.seeds.find((s) => s.name === element);
    if (seed && parameterProps(seed.schema).length) list.push({ id: `seed:${element}`, title: `Seed: ${element}` });
  }
  form.modifications.forEach((m, i) => list.push({ id: `modification:${i}`, title: `Modification ${i + 1}: ${m.kind}` }));
  form.anomalies.forEach((a, i) => list.push({ id: `anomaly:${i}`, title: `Anomaly ${i + 1}: ${a.kind}` }));
  list.push({ id: "review", title: "Review" });
  return list;
}

export async function formsPage(root, stepId) {
  const reg = await components();
  const all = await steps();
  const current = all.find((s) => s.id === stepId) || all.find((s) => s.id === form.step) || all[0];
  form.step = current.id;
  saveForm();
  const index = all.indexOf(current);
  const body = h("div", { class: "form-page", id: "form-page", "data-step": current.id });
  let validate = () => true;
  const changed = () => saveForm();

  const go = async (target) => {
    if (target.id !== current.id && all.indexOf(target) > index && !validate()) {
      showStatus("fix the marked fields first", "error");
      return;
    }
    location.hash = `#/custom/${encodeURIComponent(target.id)}`;
  };

  if (current.id === "basics") {
    const root_ = (await schema()).properties;
    const props = { name: root_.name, height: root_.height, width: root_.width, scale: root_.scale };
    const box = fieldset("basics", { properties: props }, form.basics, changed);
    const sizeError = h("div", { class: "field-error", id: "basics-size-error", role: "alert" });
    validate = () => {
      let ok = box.validate();
      const cells = Number(form.basics.height) * Number(form.basics.width);
      sizeError.textContent = ok && cells > reg.limits.max_cells
        ? `height × width = ${cells} is over the cap of ${reg.limits.max_cells} cells` : "";
      ok = ok && !sizeError.textContent;
      return ok;
    };
    body.append(h("p", { class: "muted" }, "Name and size of the environment (thesis 3.5.1)."), box, sizeError);
  } else if (current.id === "elements") {
    const list = h("div", { class: "choices" });
    for (const element of reg.elements) {
      const required = REQUIRED_ELEMENTS.includes(element.name);
      const box = h("input", { type: "checkbox", id: `element-${element.key}`, value: element.name,
                               disabled: required });
      box.checked = required || form.elements.includes(element.name);
      box.addEventListener("change", () => {
        form.elements = reg.elements.map((e) => e.name).filter((name) =>
          REQUIRED_ELEMENTS.includes(name) || document.getElementById(`element-${reg.elements.find((e) => e.name === name).key}`).checked);
        saveForm();
        formsPage(root, current.id);
      });
      list.append(h("label", { class: "choice" }, box, ` ${element.name} (${element.unit})`,
        h("span", { class: "help" }, required ? " required in every environment" : ` ${element.description || ""}`)));
    }
    body.append(h("p", { class: "muted" }, "Element types present in the environment; each gets a seed page."), list);
  } else if (current.id === "modifications" || current.id === "anomalies") {
    const kind = current.id;
    const registryItems = kind === "modifications" ? reg.modifications : reg.anomalies;
    const chosen = form[kind];
    const problems = h("div", { class: "field-error", id: `${kind}-error`, role: "alert" });
    const added = h("ol", { class: "chosen", id: `${kind}-chosen` },
      chosen.map((item, i) => h("li", {}, item.kind, " ",
        h("button", { class: "small", type: "button", onclick: () => { chosen.splice(i, 1); saveForm(); formsPage(root, current.id); } },
          "remove"))));
    const adders = registryItems.map((item) => h("div", { class: "adder" },
      h("button", { type: "button", "data-add": item.name, onclick: () => {
        chosen.push({ kind: item.name, params: defaultsOf(item.schema) });
        saveForm(); formsPage(root, current.id);
      } }, `Add ${item.name}`),
      h("span", { class: "help" }, ` ${item.description}`,
        item.elements && item.elements.length ? ` (needs ${item.elements.join(", ")})` : "")));
    validate = () => {
      if (kind !== "modifications") return true;
      const missing = chosen.flatMap((m) => (reg.modifications.find((r) => r.name === m.kind)?.elements || [])
        .filter((e) => !form.elements.includes(e)).map((e) => `${m.kind} needs ${e}: select it under Element types`));
      problems.textContent = [...new Set(missing)].join("; ");
      return !missing.length;
    };
    body.append(h("p", { class: "muted" }, kind === "modifications"
      ? "Terrain modifications, applied in order (they never overlap)." : "Anomalies placed on hazard-free cells."),
      h("div", { class: "adders" }, adders), h("h3", {}, "In this template"),
      chosen.length ? added : h("p", { class: "muted", id: `${kind}-none` }, "none yet"), problems);
    validate();
  } else if (current.id.startsWith("seed:")) {
    const element = current.id.slice(5);
    const seed = reg.seeds.find((s) => s.name === element);
    form.seeds[element] = { ...defaultsOf(seed.schema), ...(form.seeds[element] || {}) };
    const box = fieldset(`seed-${element}`, seed.schema, form.seeds[element], changed);
    validate = box.validate;
    body.append(h("p", { class: "muted" }, seed.description), box);
  } else if (current.id.startsWith("modification:") || current.id.startsWith("anomaly:")) {
    const [kind, i] = current.id.split(":");
    const item = (kind === "modification" ? form.modifications : form.anomalies)[Number(i)];
    const entry = (kind === "modification" ? reg.modifications : reg.anomalies).find((r) => r.name === item.kind);
    item.params = { ...defaultsOf(entry.schema), ...item.params };
    const box = fieldset(`${kind}-${i}`, entry.schema, item.params, changed);
    validate = box.validate;
    body.append(h("p", { class: "muted" }, entry.description), box);
  } else {
    body.append(await reviewPanel(all));
  }

  const nav = h("nav", { class: "steps", "aria-label": "form pages" }, all.map((s, i) =>
    h("button", { type: "button", class: s.id === current.id ? "step active" : "step", "data-step": s.id,
                  onclick: () => go(s) }, `${i + 1}. ${s.title}`)));
  const buttons = h("div", { class: "buttons" },
    h("button", { type: "button", id: "form-back", disabled: index === 0, onclick: () => go(all[index - 1]) }, "Back"),
    index < all.length - 1
      ? h("button", { type: "button", id: "form-next", class: "primary", onclick: () => go(all[index + 1]) }, "Next")
      : null,
    h("button", { type: "button", id: "form-reset", class: "quiet", onclick: () => {
      if (confirm("Clear every field of this template?")) { resetForm(); location.hash = "#/custom/basics"; }
    } }, "Start over"));
  root.replaceChildren(h("section", { class: "page forms" },
    h("h1", {}, "Custom environment"), nav, h("h2", {}, current.title), body, buttons));
}

export function templateFromForm(reg) {
  const elements = reg.elements.map((e) => e.name).filter((n) => form.elements.includes(n));
  const seeds = {};
  for (const element of elements) {
    const seed = reg.seeds.find((s) => s.name === element);
    if (seed) seeds[element] = { ...defaultsOf(seed.schema), ...(form.seeds[element] || {}) };
  }
  const tagged = (items, registryItems) => items.map((item) => {
    const entry = registryItems.find((r) => r.name === item.kind);
    const [tag, value] = tagOf(entry.schema);
    return { [tag]: value, ...item.params };
  });
  return {
    name: form.basics.name, height: Number(form.basics.height), width: Number(form.basics.width),
    scale: Number(form.basics.scale), elements, seeds,
    "terrain-modifications": tagged(form.modifications, reg.modifications),
    anomalies: tagged(form.anomalies, reg.anomalies),
  };
}

// Fill the forms from a template object (a loaded, random or built-in one).
export async function formFromTemplate(template) {
  const reg = await components();
  const [modTag] = reg.modifications.length ? tagOf(reg.modifications[0].schema) : ["terrain-modification"];
  const [anomalyTag] = reg.anomalies.length ? tagOf(reg.anomalies[0].schema) : ["anomaly"];
  const flat = (obj, skip) => Object.fromEntries(Object.entries(obj || {}).filter(([k]) => k !== skip)
    .map(([k, v]) => [k, plainValue(v)]));
  form = {
    basics: { name: template.name, height: template.height, width: template.width, scale: plainValue(template.scale) ?? 10 },
    elements: [...new Set([...REQUIRED_ELEMENTS, ...template.elements])],
    seeds: Object.fromEntries(Object.entries(template.seeds || {}).map(([k, v]) => [k, flat(v)])),
    modifications: (template["terrain-modifications"] || []).map((m) => ({ kind: m[modTag], params: flat(m, modTag) })),
    anomalies: (template.anomalies || []).map((a) => ({ kind: a[anomalyTag], params: flat(a, anomalyTag) })),
    seed: 0, step: "review",
  };
  saveForm();
}

async function reviewPanel(all) {
  const reg = await components();
  const template = templateFromForm(reg);
  const rows = [];
  const add = (page, name, value) => rows.push(h("tr", {}, h("td", {}, page), h("td", {}, name), h("td", {}, String(value))));
  for (const [k, v] of Object.entries(form.basics)) add("Environment", k, v);
  add("Element types", "elements", template.elements.join(", "));
  for (const [element, values] of Object.entries(template.seeds)) {
    for (const [k, v] of Object.entries(values)) add(`Seed: ${element}`, k, v);
  }
  template["terrain-modifications"].forEach((m, i) => {
    for (const [k, v] of Object.entries(m)) add(`Modification ${i + 1}`, k, v);
  });
  template.anomalies.forEach((a, i) => {
    for (const [k, v] of Object.entries(a)) add(`Anomaly ${i + 1}`, k, v);
  });
  const errors = h("ul", { class: "server-errors", id: "review-errors", role: "alert" });
  const seedInput = h("input", { type: "number", id: "review-seed", min: 0, step: 1, value: form.seed ?? 0 });
  const nameInput = h("input", { type: "text", id: "review-save-name", placeholder: "name to save as",
                                 value: template.name.replace(/[^A-Za-z0-9_.-]/g, "-") });
  const showErrors = (error) => {
    errors.replaceChildren(...(error.errors.length ? error.errors : [{ field: "", message: error.message }])
      .map((e) => h("li", {}, e.field ? `${e.field}: ${e.message}` : e.message)));
  };
  const build = async () => {
    const seed = checkValue({ type: "integer", minimum: 0 }, seedInput.value);
    if (seed.error) { errors.replaceChildren(h("li", {}, `world seed: ${seed.error}`)); return; }
    form.seed = seed.value; saveForm();
    try {
      const reply = await api("/api/worlds/build", { template, seed: seed.value });
      session.current = { world: reply.world, template: reply.template, seed: seed.value, source: "custom" };
      location.hash = "#/view";
    } catch (error) {
      if (error instanceof ApiError) showErrors(error); else throw error;
    }
  };
  const save = async () => {
    try {
      const reply = await api("/api/templates", { name: nameInput.value, template });
      showStatus(`saved template ${reply.saved}`);
    } catch (error) {
      if (error instanceof ApiError) showErrors(error); else throw error;
    }
  };
  // every page must pass its checks before the template can be submitted
  const invalid = pagesWithErrors(reg, template);
  return h("div", {},
    h("table", { class: "review", id: "review-table" }, h("thead", {}, h("tr", {}, h("th", {}, "page"), h("th", {}, "field"), h("th", {}, "value"))), h("tbody", {}, rows)),
    invalid.length ? h("p", { class: "field-error", id: "review-invalid" }, `Fix these pages first: ${invalid.join(", ")}`) : null,
    h("div", { class: "row" }, labelled("review-seed", "world seed", seedInput),
      h("button", { type: "button", class: "primary", id: "build-world", disabled: invalid.length > 0, onclick: build }, "Build world")),
    h("div", { class: "row" }, labelled("review-save-name", "save the template as", nameInput),
      h("button", { type: "button", id: "save-template", onclick: save }, "Save template")),
    errors);
}

function pagesWithErrors(reg, template) {
  const bad = [];
  const check = (label, componentSchema, values) => {
    if (parameterProps(componentSchema).some(([key, prop]) => checkValue(prop, values[key]).error)) bad.push(label);
  };
  if (["name", "height", "width", "scale"].some((p) => form.basics[p] === undefined || form.basics[p] === "")) {
    bad.push("Environment");
  }
  for (const element of template.elements) {
    const seed = reg.seeds.find((s) => s.name === element);
    if (seed) check(`Seed: ${element}`, seed.schema, template.seeds[element] || {});
  }
  if (form.modifications.some((m) => (reg.modifications.find((r) => r.name === m.kind).elements || [])
    .some((e) => !template.elements.includes(e)))) bad.push("Terrain modifications");
  form.modifications.forEach((m, i) =>
    check(`Modification ${i + 1}`, reg.modifications.find((r) => r.name === m.kind).schema, m.params));
  form.anomalies.forEach((a, i) =>
    check(`Anomaly ${i + 1}`, reg.anomalies.find((r) => r.name === a.kind).schema, a.params));
  return bad;
}
