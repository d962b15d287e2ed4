// The service's page: a client of its own API. Reconstruct (POST /reconstruct with the photo, an
// optional box, category, background mode; the JSON answer with stages=true is drawn with three.js)
// and the registry (GET /models..., activate, roll back, delete with the admin token, which lives in
// this module's memory only). Every error is shown as the API words it (problem+json detail).
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";

const $ = (id) => document.getElementById(id);
const TIMEOUT_MS = 60000;
const MAX_CANVAS_SIDE = 1600;

const state = {
  file: null, // the photo as sent (File or Blob)
  bitmap: null, // the photo as displayed (EXIF orientation applied)
  scale: 1, // photo pixels per canvas pixel
  box: null, // [x0, y0, x1, y1] in photo pixels as displayed
  cutoutBox: null, // the cut-out's box the service answered with
  last: null, // the last JSON answer
  token: "", // the admin token: memory only, never stored
};

// ---------------------------------------------------------------- API
class ApiError extends Error {}

async function problemText(response) {
  let text = `${response.status} ${response.statusText}`;
  try {
    const p = await response.json();
    if (p && p.detail) text = `${p.status || response.status} ${p.title || response.statusText}: ${p.detail}`;
  } catch (_) { /* not JSON: the status line says it */ }
  return text;
}

async function api(path, { method = "GET", body, headers = {}, as = "json" } = {}) {
  const controller = new AbortController();
  const timer = setTimeout(() => controller.abort(), TIMEOUT_MS);
  try {
    let response;
    try {
      response = await fetch(path, { method, body, headers, signal: controller.signal });
    } catch (e) {
      throw new ApiError(e.name === "AbortError"
        ? `The service did not answer within ${TIMEOUT_MS / 1000} s.`
        : `The service could not be reached (${e.message}).`);
    }
    if (!response.ok) throw new ApiError(await problemText(response));
    if (response.status === 204) return null;
    return as === "blob" ? { blob: await response.blob(), headers: response.headers } : await response.json();
  } finally {
    clearTimeout(timer);
  }
}

function adminHeaders() {
  return state.token ? { Authorization: `Bearer ${state.token}` } : {};
}

function showError(element, error) {
  element.textContent = error instanceof Error ? error.message : String(error);
  element.hidden = false;
}

// ---------------------------------------------------------------- the photo and its box
const photo = $("photo");
const ctx = photo.getContext("2d");

async function usePhoto(file, category) {
  $("error").hidden = true;
  let bitmap;
  try {
    bitmap = await createImageBitmap(file, { imageOrientation: "from-image" });
  } catch (_) {
    bitmap = null; // not a picture the browser reads: the service will say what it makes of it
  }
  state.file = file;
  state.bitmap = bitmap;
  state.box = null;
  state.cutoutBox = null;
  if (category) $("category").value = category;
  $("picture").hidden = bitmap === null;
  if (bitmap) {
    const side = Math.max(bitmap.width, bitmap.height);
    state.scale = side > MAX_CANVAS_SIDE ? side / MAX_CANVAS_SIDE : 1;
    photo.width = Math.round(bitmap.width / state.scale);
    photo.height = Math.round(bitmap.height / state.scale);
  }
  drawPhoto();
  $("status").textContent = bitmap
    ? `Photo ${bitmap.width} x ${bitmap.height}. Drag on it to draw a box, then Reconstruct the mesh.`
    : `${file.name || "The file"} is not a picture this browser shows; Reconstruct the mesh sends it as it is.`;
}

function drawRect(box, colour, dashed) {
  const [x0, y0, x1, y1] = box.map((v) => v / state.scale);
  ctx.save();
  ctx.lineWidth = Math.max(2, photo.width / 300);
  ctx.strokeStyle = colour;
  if (dashed) ctx.setLineDash([8, 6]);
  ctx.strokeRect(x0, y0, x1 - x0, y1 - y0);
  ctx.restore();
}

function drawPhoto() {
  if (!state.bitmap) return;
  ctx.drawImage(state.bitmap, 0, 0, photo.width, photo.height);
  if (state.cutoutBox) drawRect(state.cutoutBox, "#00c853", true);
  if (state.box) drawRect(state.box, "#ff1744", false);
  $("box-text").textContent = state.box
    ? `Box: ${state.box.join(", ")} (x0, y0, x1, y1 in pixels); it is sent with the photo.`
    : "No box: the service looks at the whole photo.";
}

function photoPoint(event) {
  const r = photo.getBoundingClientRect();
  const x = ((event.clientX - r.left) / r.width) * photo.width * state.scale;
  const y = ((event.clientY - r.top) / r.height) * photo.height * state.scale;
  const w = state.bitmap.width, h = state.bitmap.height;
  return [Math.min(Math.max(Math.round(x), 0), w), Math.min(Math.max(Math.round(y), 0), h)];
}

let dragStart = null;
photo.addEventListener("pointerdown", (e) => {
  if (!state.bitmap) return;
  photo.setPointerCapture(e.pointerId);
  dragStart = photoPoint(e);
});
photo.addEventListener("pointermove", (e) => {
  if (!dragStart) return;
  const [x, y] = photoPoint(e);
  state.box = [Math.min(dragStart[0], x), Math.min(dragStart[1], y), Math.max(dragStart[0], x), Math.max(dragStart[1], y)];
  drawPhoto();
});
photo.addEventListener("pointerup", () => {
  dragStart = null;
  if (state.box && (state.box[2] - state.box[0] < 8 || state.box[3] - state.box[1] < 8)) state.box = null;
  drawPhoto();
});
$("clear-box").addEventListener("click", () => { state.box = null; drawPhoto(); });

$("file").addEventListener("change", (e) => { if (e.target.files[0]) usePhoto(e.target.files[0]); });
const drop = $("drop");
drop.addEventListener("dragover", (e) => { e.preventDefault(); drop.classList.add("over"); });
drop.addEventListener("dragleave", () => drop.classList.remove("over"));
drop.addEventListener("drop", (e) => {
  e.preventDefault();
  drop.classList.remove("over");
  if (e.dataTransfer.files[0]) usePhoto(e.dataTransfer.files[0]);
});
document.addEventListener("paste", (e) => {
  const item = [...(e.clipboardData?.items || [])].find((i) => i.kind === "file");
  if (item) usePhoto(item.getAsFile());
});
for (const button of document.querySelectorAll(".example")) {
  button.addEventListener("click", async () => {
    try {
      const { blob } = await api(button.dataset.src, { as: "blob" });
      await usePhoto(new File([blob], button.dataset.src.split("/").pop(), { type: blob.type }),
        button.dataset.category);
    } catch (e) { showError($("error"), e); }
  });
}

// ---------------------------------------------------------------- viewers
function geometryOf(mesh) {
  const g = new THREE.BufferGeometry();
  g.setAttribute("position", new THREE.Float32BufferAttribute(mesh.vertices.flat(), 3));
  g.setIndex(mesh.faces.flat());
  g.computeVertexNormals();
  return g;
}

class Viewer {
  constructor(canvas, { controls = false } = {}) {
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.setClearColor(0xeef1f5);
    this.scene = new THREE.Scene();
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x50555c, 2.0));
    const sun = new THREE.DirectionalLight(0xffffff, 2.2);
    sun.position.set(1.5, 2.5, -2.0);
    this.scene.add(sun);
    this.camera = new THREE.PerspectiveCamera(35, 1, 0.01, 20);
    this.camera.position.set(1.0, 0.55, -1.35); // front-left, above: the object's front faces -Z
    this.camera.lookAt(0, 0, 0);
    this.material = new THREE.MeshStandardMaterial({ color: 0x8d99a8, roughness: 0.75, metalness: 0.0,
                                                     side: THREE.DoubleSide });
    this.mesh = null;
    if (controls) {
      this.controls = new OrbitControls(this.camera, canvas);
      this.controls.listenToKeyEvents(canvas);
      this.controls.addEventListener("change", () => this.render());
    }
    new ResizeObserver(() => this.resize()).observe(canvas);
  }

  resize() {
    const w = this.canvas.clientWidth, h = this.canvas.clientHeight;
    if (!w || !h) return;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  show(meshJson) {
    if (this.mesh) { this.scene.remove(this.mesh); this.mesh.geometry.dispose(); }
    this.mesh = new THREE.Mesh(geometryOf(meshJson), this.material);
    this.scene.add(this.mesh);
    this.resize();
  }

  follow(camera) {
    this.camera.position.copy(camera.position);
    this.camera.quaternion.copy(camera.quaternion);
    this.render();
  }

  render() { this.renderer.render(this.scene, this.camera); this.onRender?.(); }
}

let main = null;
let stages = null;

function viewers() {
  if (!main) {
    main = new Viewer($("viewer"), { controls: true });
    stages = ["stage-template", "stage-ffd", "stage-final"].map((id) => new Viewer($(id)));
    main.onRender = () => stages.forEach((s) => s.follow(main.camera));
  }
  return { main, stages };
}

// ---------------------------------------------------------------- reconstruct
function formData(format) {
  const f = new FormData();
  f.append("image", state.file, state.file.name || "photo");
  f.append("category", $("category").value);
  f.append("background", $("background").value);
  f.append("format", format);
  if (format === "json") f.append("stages", "true");
  if (state.box) f.append("box", state.box.join(","));
  return f;
}

function fact(dl, term, value) {
  const dt = document.createElement("dt");
  dt.textContent = term;
  const dd = document.createElement("dd");
  dd.textContent = value;
  dl.append(dt, dd);
}

function showResult(r) {
  $("result").hidden = false;
  const v = viewers();
  v.main.show(r.mesh);
  v.stages[0].show(r.stages.template);
  v.stages[1].show(r.stages.ffd);
  v.stages[2].show(r.stages.final);
  v.main.render();
  $("net-input").src = r.stages.input_png || "";
  const facts = $("facts");
  facts.replaceChildren();
  fact(facts, "Template", `${r.template_name} (node ${r.template_index})`);
  fact(facts, "Confidence", r.template_confidence.toFixed(2));
  fact(facts, "Novelty", r.novelty === null ? "not measured (no decoder in the bundle)" : r.novelty.toFixed(2));
  fact(facts, "Model version", `${r.category} ${r.model_version}`);
  fact(facts, "Cut-out", `${r.cutout.method}, ${(100 * r.cutout.fraction).toFixed(1)} % of the photo`
    + (r.cutout.box ? `, box ${r.cutout.box.join(", ")}` : ""));
  fact(facts, "Background", r.background);
  fact(facts, "Mesh", `${r.mesh.vertices.length} vertices, ${r.mesh.faces.length} faces`);
  const warnings = $("warnings");
  warnings.hidden = r.warnings.length === 0;
  warnings.textContent = r.warnings.length ? `Warnings: ${r.warnings.join(" ")}` : "";
  const body = $("timings").tBodies[0];
  body.replaceChildren();
  let total = 0;
  for (const [stage, ms] of Object.entries(r.timings_ms)) {
    total += ms;
    const tr = body.insertRow();
    tr.insertCell().textContent = stage;
    const td = tr.insertCell();
    td.className = "num";
    td.textContent = ms.toFixed(1);
  }
  const tr = body.insertRow();
  tr.insertCell().textContent = "total";
  const td = tr.insertCell();
  td.className = "num";
  td.textContent = total.toFixed(1);
  state.cutoutBox = r.cutout.box;
  drawPhoto();
}

$("form").addEventListener("submit", async (e) => {
  e.preventDefault();
  $("error").hidden = true;
  if (!state.file) { showError($("error"), "Choose a photo first (or an example)."); return; }
  const go = $("go");
  go.disabled = true;
  $("status").textContent = "Reconstructing…";
  const t0 = performance.now();
  try {
    const r = await api("/reconstruct", { method: "POST", body: formData("json") });
    state.last = r;
    showResult(r);
    $("status").textContent = `Done in ${Math.round(performance.now() - t0)} ms: ${r.template_name}, `
      + `version ${r.model_version}.`;
  } catch (err) {
    $("status").textContent = "";
    showError($("error"), err);
  } finally {
    go.disabled = false;
  }
});

async function download(format) {
  $("error").hidden = true;
  try {
    const { blob } = await api("/reconstruct", { method: "POST", body: formData(format), as: "blob" });
    const a = document.createElement("a");
    a.href = URL.createObjectURL(blob);
    a.download = `${$("category").value}.${format}`;
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
  } catch (err) { showError($("error"), err); }
}

function other(format) { return format === "glb" ? "obj" : "glb"; }
function labelDownloads() {
  const f = $("format").value;
  $("download").textContent = `Download ${f.toUpperCase()}`;
  $("download-other").textContent = `Download ${other(f).toUpperCase()}`;
}
$("format").addEventListener("change", labelDownloads);
$("download").addEventListener("click", () => download($("format").value));
$("download-other").addEventListener("click", () => download(other($("format").value)));

// ---------------------------------------------------------------- registry
function metric(m, key, digits) {
  return typeof m?.[key] === "number" ? m[key].toFixed(digits) : "–";
}

function actionButton(text, label, onClick, disabled = false) {
  const b = document.createElement("button");
  b.type = "button";
  b.textContent = text;
  b.setAttribute("aria-label", label);
  b.disabled = disabled;
  b.addEventListener("click", onClick);
  return b;
}

async function change(what, method, path) {
  const status = $("registry-status");
  $("registry-error").hidden = true;
  status.textContent = `${what}…`;
  try {
    await api(path, { method, headers: adminHeaders() });
    // "done" once the view shows it, so that it is true when it is announced
    const shown = await loadRegistry(false);
    status.textContent = shown ? `${what}: done.` : `${what}: done; the registry could not be reloaded.`;
  } catch (err) {
    status.textContent = "";
    showError($("registry-error"), err);
  }
}

function categoryBlock(c, versions) {
  const box = document.createElement("section");
  box.className = "category";
  box.setAttribute("aria-label", c.name);
  const h = document.createElement("h3");
  h.textContent = `${c.name}: ${c.active_version ?? "no active version"}`;
  box.append(h);
  const p = document.createElement("p");
  p.textContent = `Served by this worker: ${c.loaded_version ?? "none"}. Before it: ${c.previous_version ?? "none"}.`;
  box.append(p, actionButton("Roll back", `Roll back ${c.name} to ${c.previous_version ?? "nothing"}`,
    () => change(`Rolling ${c.name} back`, "POST", `/models/${encodeURIComponent(c.name)}/rollback`),
    !c.previous_version));
  const wrap = document.createElement("div");
  wrap.className = "versions";
  const table = document.createElement("table");
  table.createCaption().textContent = `Versions of ${c.name}`;
  const head = table.createTHead().insertRow();
  for (const t of ["version", "status", "made", "accuracy", "IoU", "dist 3D", "pushed by", "actions", "report"]) {
    const th = document.createElement("th");
    th.scope = "col";
    th.textContent = t;
    head.append(th);
  }
  const body = table.createTBody();
  for (const v of versions) {
    const tr = body.insertRow();
    tr.insertCell().textContent = v.version;
    const s = tr.insertCell();
    s.textContent = v.status;
    if (v.status === "active") s.className = "status-active";
    tr.insertCell().textContent = v.created_at.slice(0, 10);
    for (const [k, d] of [["accuracy", 3], ["iou", 3], ["dist3d", 4]]) {
      const td = tr.insertCell();
      td.className = "num";
      td.textContent = metric(v.metrics, k, d);
    }
    tr.insertCell().textContent = v.pushed_by;
    const actions = tr.insertCell();
    const path = `/models/${encodeURIComponent(c.name)}/versions/${encodeURIComponent(v.version)}`;
    actions.append(
      actionButton("Activate", `Activate ${c.name} ${v.version}`,
        () => change(`Activating ${c.name} ${v.version}`, "POST", `${path}/activate`), v.status === "active"),
      " ",
      actionButton("Delete", `Delete ${c.name} ${v.version}`, () => {
        if (window.confirm(`Delete ${c.name} ${v.version}? Its files go too.`)) {
          change(`Deleting ${c.name} ${v.version}`, "DELETE", path);
        }
      }, v.status === "active"));
    const report = tr.insertCell();
    const details = document.createElement("details");
    const summary = document.createElement("summary");
    summary.textContent = "all metrics";
    const pre = document.createElement("pre");
    pre.textContent = JSON.stringify(v.metrics, null, 2);
    details.append(summary, pre);
    report.append(details);
  }
  wrap.append(table);
  box.append(wrap);
  return box;
}

async function loadRegistry(clearStatus = true) {
  if (clearStatus) $("registry-status").textContent = "Loading the registry…";
  $("registry-error").hidden = true;
  try {
    const doc = await api("/models");
    const blocks = [];
    for (const c of doc.categories) {
      const versions = await api(`/models/${encodeURIComponent(c.name)}/versions`);
      blocks.push(categoryBlock(c, versions.versions));
    }
    $("categories").replaceChildren(...blocks);
    if (clearStatus) $("registry-status").textContent = `${doc.count} categories.`;
    return true;
  } catch (err) {
    $("registry-status").textContent = "";
    showError($("registry-error"), err);
    return false;
  }
}

$("token").addEventListener("input", (e) => { state.token = e.target.value; });
$("token-form").addEventListener("submit", (e) => { e.preventDefault(); loadRegistry(); });

// ---------------------------------------------------------------- views
function showView(name) {
  for (const v of ["reconstruct", "registry"]) {
    $(`view-${v}`).hidden = v !== name;
    $(`tab-${v}`).setAttribute("aria-pressed", String(v === name));
  }
  if (name === "registry") loadRegistry();
}
$("tab-reconstruct").addEventListener("click", () => showView("reconstruct"));
$("tab-registry").addEventListener("click", () => showView("registry"));

async function loadCategories() {
  try {
    const doc = await api("/models");
    const select = $("category");
    select.replaceChildren(...doc.categories.filter((c) => c.active_version).map((c) => new Option(c.name, c.name)));
    for (const b of document.querySelectorAll(".example")) {
      b.hidden = !doc.categories.some((c) => c.name === b.dataset.category && c.active_version);
    }
  } catch (err) { showError($("error"), err); }
}

labelDownloads();
loadCategories();
