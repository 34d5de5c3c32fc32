// The monitor page: one websocket, one store of the run's state, panels that draw it.
// Messages: docs/monitor.md. The store applies snapshots and batches; panels redraw on the next frame.
import { TreeView } from "./tree_view.js";
import { DetailPanel } from "./detail.js";
import { WorldPanel } from "./world_panel.js";
import { Timeline } from "./timeline.js";
import { Cameras } from "./cameras.js";
import { Controls } from "./controls.js";

const token = new URLSearchParams(location.search).get("token") || "";

export class Store {
  constructor() { this.reset({}); }
  reset(state) {
    const tree = state.tree || {};
    this.header = state.header || {};
    this.run = state.run || { status: "idle" };
    this.nodes = tree.nodes || [];
    this.generation = tree.generation || 0;
    this.status = new Map(Object.entries(tree.status || {}).map(([k, v]) => [Number(k), v]));
    this.results = new Map(Object.entries(tree.results || {}).map(([k, v]) => [Number(k), v]));
    const world = state.world || {};
    this.elements = new Map((world.elements || []).map((e) => [e.id, e]));
    this.hypotheses = world.hypotheses || [];
    const tl = state.timeline || {};
    this.bars = new Map((tl.bars || []).map((b) => [b.key, b]));
    this.marks = tl.marks || [];
    this.images = new Map((state.images || []).map((i) => [`${i.camera}/${i.channel}`, i]));
    this.prompts = new Map((state.prompts || []).map((p) => [p.id, p]));
  }
  // the status a page shows: a failure that was a check answered no is "answered"
  shown(id) {
    const s = this.status.get(id) || "idle";
    if (s === "failure") { const r = this.results.get(id); if (r && r.answered && r.status === "failure") return "answered"; }
    return s;
  }
}

class App {
  constructor() {
    this.store = new Store();
    this.token = token;
    this.dirty = new Set();
    this.changedElements = new Set();
    this.requests = new Map();
    this.nextRequest = 1;
    this.mode = "idle";
    this.seq = 0;
    this.tree = new TreeView(this, document.getElementById("tree-viewport"), document.getElementById("tree-canvas"));
    this.detail = new DetailPanel(this, document.getElementById("detail"));
    this.world = new WorldPanel(this);
    this.timeline = new Timeline(this, document.getElementById("timeline"));
    this.cameras = new Cameras(this, document.getElementById("cameras"));
    this.controls = new Controls(this);
    this.scene = null; // made when its tab is first shown (WebGL is not free)
    this.setupTabs();
    this.connect();
  }
  setupTabs() {
    for (const b of document.querySelectorAll(".tabs button")) {
      b.onclick = async () => {
        for (const o of document.querySelectorAll(".tabs button")) o.classList.toggle("active", o === b);
        for (const t of document.querySelectorAll(".tab")) t.classList.toggle("active", t.id === `tab-${b.dataset.tab}`);
        if (b.dataset.tab === "scene") await this.showScene();
      };
    }
  }
  async showScene() {
    if (!this.scene) {
      const { Scene3D } = await import("./scene3d.js");
      this.scene = new Scene3D(this, document.getElementById("scene"));
    }
    this.scene.resize();
    this.scene.rebuild();
  }
  connect() {
    const proto = location.protocol === "https:" ? "wss" : "ws";
    this.ws = new WebSocket(`${proto}://${location.host}/ws?token=${encodeURIComponent(token)}`);
    this.ws.onmessage = (e) => this.receive(JSON.parse(e.data));
    this.ws.onclose = () => { this.setMode("disconnected"); setTimeout(() => this.connect(), 1000); };
  }
  send(type, fields = {}) {
    const request = this.nextRequest++;
    return new Promise((resolve, reject) => {
      this.requests.set(request, { resolve, reject });
      this.ws.send(JSON.stringify({ type, request, ...fields }));
    });
  }
  setMode(mode) {
    this.mode = mode;
    const el = document.getElementById("mode");
    el.textContent = mode;
    document.getElementById("replay-controls").hidden = mode !== "replay";
    this.controls.update();
  }
  receive(msg) {
    const t = msg.type;
    if (t === "hello") { this.setMode(msg.mode); return; }
    if (t === "snapshot") { this.seq = msg.seq; this.applySnapshot(msg.state); return; }
    if (t === "batch") { this.seq = msg.seq; for (const item of msg.items) this.applyItem(item); this.schedule(); return; }
    if (t === "reply" || t === "error") {
      const pending = this.requests.get(msg.request);
      if (pending) { this.requests.delete(msg.request); t === "error" ? pending.reject(new Error(msg.message)) : pending.resolve(msg); }
      if (t === "error") this.say(msg.message, true);
    }
  }
  applySnapshot(state) {
    const generation = this.store.generation;
    this.store.reset(state);
    if (state.run && state.run.replay) this.setMode("replay");
    else if (this.mode === "replay") this.setMode(this.store.nodes.length ? "live" : "idle");
    this.tree.setTree(this.store.generation !== generation || !this.tree.rows.length);
    for (const k of ["tree", "detail", "world", "timeline", "cameras", "controls", "scene", "header", "hypotheses"]) this.dirty.add(k);
    this.schedule();
  }
  applyItem(item) {
    const s = this.store;
    switch (item.type) {
      case "tree": {
        const tree = item.tree;
        s.nodes = tree.nodes; s.generation = tree.generation; s.status = new Map(); s.results = new Map();
        this.tree.setTree(true); this.dirty.add("tree"); break;
      }
      case "status":
        for (const [k, v] of Object.entries(item.nodes)) { s.status.set(Number(k), v); this.tree.touch(Number(k)); }
        this.dirty.add("tree"); break;
      case "result": s.results.set(item.node, item.result); this.tree.touch(item.node); this.dirty.add("tree"); this.dirty.add("detail"); break;
      case "progress":
        s.run.sim_time = item.sim_time; s.run.ticks = item.ticks; this.dirty.add("header");
        if (performance.now() - (this.timelineDrawn || 0) > 250) { this.timelineDrawn = performance.now(); this.dirty.add("timeline"); }
        break;
      case "run": s.run = item.run; this.dirty.add("header"); this.dirty.add("controls"); break;
      case "header": s.header = item.header; this.dirty.add("header"); break;
      case "world_reset":
        s.elements = new Map(item.elements.map((e) => [e.id, e])); s.hypotheses = item.hypotheses;
        this.dirty.add("world"); this.dirty.add("scene"); this.dirty.add("hypotheses"); break;
      case "world":
        for (const e of item.changed) { s.elements.set(e.id, e); this.changedElements.add(e.id); }
        for (const id of item.removed) { s.elements.delete(id); this.changedElements.add(id); }
        this.dirty.add("world"); this.dirty.add("scene"); break;
      case "hypotheses": s.hypotheses = item.hypotheses; this.dirty.add("hypotheses"); break;
      case "bar": s.bars.set(item.bar.key, item.bar); this.dirty.add("timeline"); break;
      case "mark": s.marks.push(item.mark); this.dirty.add("timeline"); break;
      case "image": s.images.set(`${item.camera}/${item.channel}`, item); this.dirty.add("cameras"); this.dirty.add("scene"); break;
      case "prompt":
        if (item.prompt.answer == null) s.prompts.set(item.prompt.id, item.prompt); else s.prompts.delete(item.prompt.id);
        this.dirty.add("controls"); break;
    }
  }
  schedule() {
    if (this.frame) return;
    this.frame = requestAnimationFrame(() => { this.frame = null; this.render(); });
  }
  render() {
    const d = this.dirty;
    if (d.has("tree")) this.tree.render();
    if (d.has("header")) this.renderHeader();
    if (d.has("detail")) this.detail.render();
    if (d.has("world")) this.world.render(this.changedElements);
    if (d.has("hypotheses")) this.world.renderHypotheses();
    if (d.has("timeline")) this.timeline.render();
    if (d.has("cameras")) this.cameras.render();
    if (d.has("controls")) this.controls.update();
    if (d.has("scene") && this.scene) this.scene.update(this.changedElements);
    if (d.has("world")) this.changedElements = new Set();
    d.clear();
  }
  renderHeader() {
    const { header, run } = this.store;
    document.getElementById("task-name").textContent = header.task ? `task '${header.task}'` : (run.task ? `task '${run.task}'` : "");
    const st = document.getElementById("run-status");
    const status = run.paused ? "paused" : (run.status || "idle");
    st.textContent = status; st.className = `pill status-${status}`; st.dataset.status = status;
    const clock = run.replay ? `t ${run.replay.t.toFixed(2)} / ${run.replay.duration.toFixed(2)} s · event ${run.replay.events}/${run.replay.total}` :
      `${(run.sim_time || 0).toFixed(2)} s · tick ${run.ticks || 0}`;
    document.getElementById("run-clock").textContent = clock + (run.message ? ` · ${run.message}` : "");
    this.timeline.updateReplay(run.replay);
  }
  say(text, error = false) {
    const el = document.getElementById("message");
    el.textContent = text; el.hidden = !text; el.className = error ? "message" : "message info";
    clearTimeout(this.sayTimer);
    this.sayTimer = setTimeout(() => { el.hidden = true; }, 8000);
  }
  select(nodeId) { this.selectedNode = nodeId; this.selectedBar = null; this.tree.markSelected(); this.detail.render(); }
  selectBar(bar) { this.selectedBar = bar; if (bar.node != null) { this.selectedNode = bar.node; this.tree.reveal(bar.node); } this.detail.render(); }
  selectElement(id) { this.world.select(id); }
}

window.monitor = new App();
