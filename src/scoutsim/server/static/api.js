// Talking to the SCOUt server, and the little state the pages share.

export class ApiError extends Error {
  constructor(status, detail, errors) {
    super(detail);
    this.status = status;
    this.errors = errors || [];
  }
}

export async function api(path, body) {
  const options = body === undefined ? {} : {
    method: "POST",
    headers: { "Content-Type": "application/json" },
    body: JSON.stringify(body),
  };
  const response = await fetch(path, options);
  const text = await response.text();
  let data = null;
  try { data = text ? JSON.parse(text) : null; } catch (_) { data = text; }
  if (!response.ok) {
    const detail = data && data.detail ? data.detail : `${response.status} ${response.statusText}`;
    throw new ApiError(response.status, detail, data && data.errors);
  }
  return data;
}

let registry = null;
export async function components() {
  if (!registry) registry = await api("/api/components");
  return registry;
}

let templateSchema = null;
export async function schema() {
  if (!templateSchema) templateSchema = await api("/api/templates/schema");
  return templateSchema;
}

// What is being viewed: {world, template, seed, source, operation?, knowledge?, name?}
export const session = { current: null };

export function showStatus(message, kind = "info") {
  const box = document.getElementById("status");
  box.textContent = message;
  box.className = kind;
  if (kind !== "error") {
    clearTimeout(showStatus.timer);
    showStatus.timer = setTimeout(() => { box.textContent = ""; box.className = ""; }, 4000);
  }
}

export function h(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs || {})) {
    if (value === undefined || value === null || value === false) continue;
    if (key === "class") node.className = value;
    else if (key.startsWith("on")) node.addEventListener(key.slice(2), value);
    else if (key === "text") node.textContent = value;
    else node.setAttribute(key, value === true ? "" : value);
  }
  for (const child of children.flat()) {
    if (child === null || child === undefined || child === false) continue;
    node.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return node;
}

export function fmt(value, digits = 2) {
  if (value === null || value === undefined) return "–";
  if (typeof value !== "number") return String(value);
  if (Number.isInteger(value)) return String(value);
  return value.toFixed(digits);
}
