// 3D view of a case's browser files (web/manifest.json + surface_NNNN.vtp / section_NNNN.vtp) in vtk.js
// (vendored UMD, window.vtk). Cells are coloured by von Mises stress of the gelatin (turbo, fixed range
// over all times so snapshots compare); the bullet is drawn grey. Half and quarter models are mirrored.
import { fetchBytes } from "./api.js";
import { BULLET_RGB, TURBO } from "./colormap.js";

const MIRRORS = {
  full: [[1, 1, 1]],
  half: [[1, 1, 1], [1, -1, 1]],
  quarter: [[1, 1, 1], [-1, 1, 1], [1, -1, 1], [-1, -1, 1]],
};

/** Parse a .vtp (ArrayBuffer) into a vtkPolyData. */
export function parseVtp(buffer) {
  const reader = window.vtk.IO.XML.vtkXMLPolyDataReader.newInstance();
  reader.parseAsArrayBuffer(guardAppendedEnd(buffer));
  return reader.getOutputData(0);
}

/**
 * vtk.js (37.3.1) finds the end of raw appended data with /\n\s*<\/AppendedData>/, so when the last
 * data byte is a newline (about 1 file in 256 with zlib) it cuts that byte off and the last array fails
 * to inflate ("Invalid typed array length"). VTK's writer ends the data with "\n" + indent + the tag;
 * put one non-space byte before that newline. The byte lies after every array's declared length.
 */
export function guardAppendedEnd(buffer) {
  const bytes = new Uint8Array(buffer);
  const tag = new TextEncoder().encode("</AppendedData>");
  let p = -1;
  search: for (let i = bytes.length - tag.length; i >= Math.max(0, bytes.length - 4096); i--) {
    for (let k = 0; k < tag.length; k++) if (bytes[i + k] !== tag[k]) continue search;
    p = i;
    break;
  }
  if (p < 0) return buffer;
  let q = p - 1;
  while (q >= 0 && bytes[q] === 0x20) q--;  // the writer's indent
  if (q < 0 || bytes[q] !== 0x0a) return buffer;
  const out = new Uint8Array(bytes.length + 1);
  out.set(bytes.subarray(0, q), 0);
  out[q] = 0x58;  // "X"
  out.set(bytes.subarray(q), q + 1);
  return out.buffer;
}

/** Which material ids are gelatin: names containing "gel"; else the most common id. */
export function gelatinIds(manifest, materialArray) {
  const names = manifest.materials || {};
  const ids = Object.entries(names).filter(([, n]) => /gel/i.test(String(n))).map(([k]) => Number(k));
  if (ids.length) return new Set(ids);
  const counts = new Map();
  for (const m of materialArray || []) counts.set(m, (counts.get(m) || 0) + 1);
  let best = 0, bestN = -1;
  for (const [m, n] of counts) if (n > bestN) { best = m; bestN = n; }
  return new Set([best]);
}

/** Split a polydata's polys into gelatin / bullet polydata (sharing points) with the stress array. */
function split(pd, gelIds) {
  const vtk = window.vtk;
  const polys = pd.getPolys().getData();
  const cd = pd.getCellData();
  const vm = cd.getArrayByName("von_mises_MPa")?.getData();
  const mat = cd.getArrayByName("material_id")?.getData();
  const parts = { gel: { conn: [], vm: [] }, bullet: { conn: [], vm: [] } };
  let cell = 0;
  for (let i = 0; i < polys.length; cell++) {
    const n = polys[i];
    const part = !mat || gelIds.has(mat[cell]) ? parts.gel : parts.bullet;
    for (let j = 0; j <= n; j++) part.conn.push(polys[i + j]);
    part.vm.push(vm ? vm[cell] : 0);
    i += n + 1;
  }
  const make = ({ conn, vm: values }) => {
    const out = vtk.Common.DataModel.vtkPolyData.newInstance();
    out.setPoints(pd.getPoints());
    out.getPolys().setData(Uint32Array.from(conn));
    out.getCellData().setScalars(vtk.Common.Core.vtkDataArray.newInstance({
      name: "von_mises_MPa", values: Float32Array.from(values), numberOfComponents: 1 }));
    return out;
  };
  let gelMax = 0;
  for (const v of parts.gel.vm) if (v > gelMax) gelMax = v;
  return { gel: make(parts.gel), bullet: make(parts.bullet), gelMax, cells: cell };
}

export class Viewer3D {
  /**
   * container: element to render into; manifest: the parsed manifest; fileUrl(name) → URL of a file in
   * the manifest's folder. onStatus(text) for the status line.
   */
  constructor(container, manifest, fileUrl, { onStatus = () => {} } = {}) {
    const vtk = window.vtk;
    if (!vtk) throw new Error("vtk.js did not load");
    this.manifest = manifest;
    this.fileUrl = fileUrl;
    this.onStatus = onStatus;
    this.symmetry = MIRRORS[manifest.symmetry] ? manifest.symmetry : "full";
    this.mode = "cut";
    this.opacity = 0.3;
    this.max = 1;
    this.threshold = null;
    this.cache = new Map();
    this.index = -1;
    this.request = 0;

    this.grw = vtk.Rendering.Misc.vtkGenericRenderWindow.newInstance({ background: [0.969, 0.976, 0.984], listenWindowResize: false });
    this.grw.setContainer(container);
    this.grw.resize();
    this.renderer = this.grw.getRenderer();
    this.renderWindow = this.grw.getRenderWindow();
    this.ro = new ResizeObserver(() => { this.grw.resize(); if (this.index >= 0) this.renderWindow.render(); });
    this.ro.observe(container);

    this.ctf = vtk.Rendering.Core.vtkColorTransferFunction.newInstance();
    this.setRange(1);
    const mapper = (scalars) => {
      const m = vtk.Rendering.Core.vtkMapper.newInstance();
      if (scalars) {
        m.setLookupTable(this.ctf);
        m.setScalarModeToUseCellData();
        m.setScalarVisibility(true);
        m.setUseLookupTableScalarRange(true);
      } else {
        m.setScalarVisibility(false);
      }
      return m;
    };
    this.gelMapper = mapper(true);
    this.sectionMapper = mapper(true);
    this.bulletMapper = mapper(false);
    this.sectionBulletMapper = mapper(false);
    if (this.symmetry === "full") {
      this.clip = vtk.Common.DataModel.vtkPlane.newInstance({ origin: [0, 0, 0], normal: [0, 1, 0] });
    }
    const actors = (m, kind) => MIRRORS[this.symmetry].map((s) => {
      const a = vtk.Rendering.Core.vtkActor.newInstance();
      a.setMapper(m);
      a.setScale(...s);
      const p = a.getProperty();
      p.setBackfaceCulling(false);
      p.setAmbient(0.4);
      p.setDiffuse(0.8);
      if (kind === "bullet") { p.setColor(...BULLET_RGB); p.setSpecular(0.4); p.setSpecularPower(30); }
      return { actor: a, mirror: s };  // vtk.js objects are frozen: keep our tags beside them
    });
    this.gelActors = actors(this.gelMapper, "gel");
    this.bulletActors = actors(this.bulletMapper, "bullet");
    this.sectionActors = actors(this.sectionMapper, "section").filter((a) => a.mirror[1] === 1);
    this.sectionBulletActors = actors(this.sectionBulletMapper, "bullet").filter((a) => a.mirror[1] === 1);
    for (const a of [...this.gelActors, ...this.bulletActors, ...this.sectionActors, ...this.sectionBulletActors]) {
      a.actor.setVisibility(false);  // until their data arrive (vtk.js logs "No input!" otherwise)
      this.renderer.addActor(a.actor);
    }
    try {
      const axes = vtk.Rendering.Core.vtkAxesActor.newInstance();
      this.orientation = vtk.Interaction.Widgets.vtkOrientationMarkerWidget.newInstance({
        actor: axes, interactor: this.grw.getInteractor() });
      this.orientation.setEnabled(true);
      this.orientation.setViewportCorner(vtk.Interaction.Widgets.vtkOrientationMarkerWidget.Corners.BOTTOM_RIGHT);
      this.orientation.setViewportSize(0.16);
      this.orientation.setMinPixelSize(70);
      this.orientation.setMaxPixelSize(110);
    } catch { /* orientation axes are a nicety */ }
    this.cameraSet = false;
  }

  setRange(max) {
    this.max = max > 0 ? max : 1;
    this.ctf.removeAllPoints();
    for (const [t, r, g, b] of TURBO) this.ctf.addRGBPoint(t * this.max, r, g, b);
    if (this.index >= 0) this.renderWindow.render();
  }

  setMode(mode) {
    this.mode = mode;
    if (this.index >= 0) { this.applyMode(); this.renderWindow.render(); }
  }

  setOpacity(alpha) {
    this.opacity = alpha;
    if (this.index >= 0) { this.applyMode(); this.renderWindow.render(); }
  }

  applyMode() {
    const cut = this.mode === "cut", whole = this.mode === "whole", section = this.mode === "section";
    // half/quarter models: their own y = 0 face is the cut; full models are clipped at y = 0
    for (const { actor, mirror } of this.gelActors) {
      actor.setVisibility(whole || (cut && mirror[1] === 1));
      actor.getProperty().setOpacity(whole ? this.opacity : 1);
    }
    if (this.clip) {
      this.gelMapper.removeAllClippingPlanes();
      if (cut) this.gelMapper.addClippingPlane(this.clip);
    }
    const showSection = this.hasSection && (section || whole || (cut && this.symmetry === "full"));
    for (const { actor } of this.sectionActors) actor.setVisibility(showSection);
    for (const { actor } of this.sectionBulletActors) actor.setVisibility(section && this.hasSection);
    for (const { actor } of this.bulletActors) actor.setVisibility(!section);
  }

  async load(index) {
    if (this.cache.has(index)) return this.cache.get(index);
    const snap = this.manifest.snapshots[index];
    const promise = (async () => {
      const [surf, sec] = await Promise.all([
        fetchBytes(this.fileUrl(snap.surface)), snap.section ? fetchBytes(this.fileUrl(snap.section)) : null]);
      const surface = parseVtp(surf);
      const mat = surface.getCellData().getArrayByName("material_id")?.getData();
      this.gelIds ??= gelatinIds(this.manifest, mat);
      const out = { surface: split(surface, this.gelIds) };
      if (sec) out.section = split(parseVtp(sec), this.gelIds);
      return out;
    })();
    this.cache.set(index, promise);
    promise.catch(() => this.cache.delete(index));
    if (this.cache.size > 12) this.cache.delete(this.cache.keys().next().value);
    return promise;
  }

  /** Show snapshot `index`; resolves when drawn. */
  async show(index) {
    const req = ++this.request;
    const snap = this.manifest.snapshots[index];
    this.onStatus(`Loading t = ${snap.time_ms.toFixed(3)} ms…`);
    let data;
    try {
      data = await this.load(index);
    } catch (err) {
      this.onStatus(`Could not load this snapshot (${err.message || err})`);
      throw err;
    }
    if (req !== this.request) return;
    this.index = index;
    this.gelMapper.setInputData(data.surface.gel);
    this.bulletMapper.setInputData(data.surface.bullet);
    this.hasSection = Boolean(data.section);
    if (data.section) {
      this.sectionMapper.setInputData(data.section.gel);
      this.sectionBulletMapper.setInputData(data.section.bullet);
    }
    this.applyMode();
    if (!this.cameraSet) { this.resetCamera(); this.cameraSet = true; }
    this.renderWindow.render();
    this.onStatus(`t = ${snap.time_ms.toFixed(3)} ms · ${data.surface.cells.toLocaleString("en-GB")} surface faces`);
    if (index + 1 < this.manifest.snapshots.length) this.load(index + 1).catch(() => {});  // prefetch
  }

  resetCamera() {
    const b = this.manifest.bounds_mm || [-50, 50, 0, 50, 0, 200];
    const mirrorY = this.symmetry !== "full";
    const ymin = mirrorY ? -b[3] : b[2];
    const xmin = this.symmetry === "quarter" ? -b[1] : b[0];
    const c = [(xmin + b[1]) / 2, (ymin + b[3]) / 2, (b[4] + b[5]) / 2];
    const d = Math.max(b[1] - xmin, b[3] - ymin, b[5] - b[4]);
    const cam = this.renderer.getActiveCamera();
    cam.setFocalPoint(...c);
    // from the cut side (−y), a little from above (−x is screen-up) and from the entry face (−z)
    cam.setPosition(c[0] - 0.45 * d, c[1] - 1.6 * d, c[2] - 0.55 * d);
    cam.setViewUp(-1, 0, 0);
    this.renderer.resetCamera();
    cam.zoom(1.55);
    this.renderer.resetCameraClippingRange();
    this.renderWindow.render();
  }

  /** Pixels that differ from the background, and distinct colours: for the "not blank" test. */
  async pixelStats() {
    this.renderWindow.render();
    const [url] = await Promise.all(this.renderWindow.captureImages());
    const img = new Image();
    await new Promise((res, rej) => { img.onload = res; img.onerror = rej; img.src = url; });
    const c = document.createElement("canvas");
    c.width = img.width; c.height = img.height;
    const ctx = c.getContext("2d");
    ctx.drawImage(img, 0, 0);
    const px = ctx.getImageData(0, 0, c.width, c.height).data;
    const bg = [px[0], px[1], px[2]];
    let differ = 0;
    const colours = new Set();
    for (let i = 0; i < px.length; i += 4) {
      if (Math.abs(px[i] - bg[0]) + Math.abs(px[i + 1] - bg[1]) + Math.abs(px[i + 2] - bg[2]) > 24) differ++;
      colours.add(((px[i] >> 4) << 8) | ((px[i + 1] >> 4) << 4) | (px[i + 2] >> 4));
    }
    return { width: c.width, height: c.height, nonBackground: differ / (px.length / 4), colours: colours.size };
  }
}
