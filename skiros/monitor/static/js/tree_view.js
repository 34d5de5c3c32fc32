// The behaviour tree as a virtualized outline: only the rows in view exist in the DOM, so a tree
// of thousands of nodes scrolls and updates at once. Zoom changes the row height; drag pans.
const MARK = { idle: "○", running: "◉", success: "✓", failure: "✗", answered: "○" };
const COMPOSITE_LABEL = { sequence: "→", selector: "?", parallel: "⇉", retry: "↻", timeout: "⏱", no_fail: "¬✗", repeat_until: "⟲", compound: "▣", skill: "" };

export class TreeView {
  constructor(app, viewport, canvas) {
    this.app = app; this.viewport = viewport; this.canvas = canvas;
    this.rowHeight = 22; this.collapsed = new Set(); this.rows = []; this.children = []; this.elements = new Map();
    this.statusLog = null; // [nodeId, status, epoch ms] of every status shown, when a bench asks (window.monitor.tree.statusLog = [])
    viewport.addEventListener("scroll", () => this.render());
    new ResizeObserver(() => this.render()).observe(viewport);
    this.setupPan();
    document.getElementById("tree-zoom-in").onclick = () => this.zoom(1.2);
    document.getElementById("tree-zoom-out").onclick = () => this.zoom(1 / 1.2);
    document.getElementById("tree-collapse").onclick = () => { this.collapseCompounds(); };
    document.getElementById("tree-expand").onclick = () => { this.collapsed.clear(); this.layout(); this.render(); };
    viewport.addEventListener("wheel", (e) => { if (e.ctrlKey) { e.preventDefault(); this.zoom(e.deltaY < 0 ? 1.1 : 1 / 1.1); } }, { passive: false });
  }
  setupPan() {
    let start = null;
    this.viewport.addEventListener("mousedown", (e) => { if (e.button === 0 && e.target === this.viewport || e.target === this.canvas) { start = [e.clientX, e.clientY, this.viewport.scrollLeft, this.viewport.scrollTop]; this.viewport.classList.add("panning"); } });
    window.addEventListener("mousemove", (e) => { if (!start) return; this.viewport.scrollLeft = start[2] - (e.clientX - start[0]); this.viewport.scrollTop = start[3] - (e.clientY - start[1]); });
    window.addEventListener("mouseup", () => { start = null; this.viewport.classList.remove("panning"); });
  }
  zoom(f) {
    const top = this.viewport.scrollTop / this.rowHeight;
    this.rowHeight = Math.max(10, Math.min(48, this.rowHeight * f));
    document.documentElement.style.setProperty("--row", `${this.rowHeight}px`);
    this.layout(); this.viewport.scrollTop = top * this.rowHeight; this.rebuildRows();
  }
  setTree(fresh) {
    const nodes = this.app.store.nodes;
    this.children = nodes.map(() => []);
    for (const n of nodes) if (n.parent != null && this.children[n.parent]) this.children[n.parent].push(n.id);
    if (fresh) { this.collapsed.clear(); if (nodes.length > 2000) this.collapseCompounds(false); }
    document.getElementById("tree-count").textContent = `${nodes.length} nodes`;
    this.layout(); this.rebuildRows();
    this.renderedAt = performance.timeOrigin + performance.now(); // epoch ms of the last new tree drawn (the bench reads it)
  }
  collapseCompounds(draw = true) {
    for (const n of this.app.store.nodes) if (n.kind === "compound" && this.children[n.id].length) this.collapsed.add(n.id);
    if (draw) { this.layout(); this.render(); }
  }
  layout() { // the visible rows: pre-order, skipping collapsed subtrees
    const nodes = this.app.store.nodes; const rows = []; const depth = new Array(nodes.length);
    if (nodes.length) {
      const stack = [[0, 0]];
      while (stack.length) {
        const [id, d] = stack.pop(); rows.push(id); depth[id] = d;
        if (!this.collapsed.has(id)) { const kids = this.children[id]; for (let i = kids.length - 1; i >= 0; i--) stack.push([kids[i], d + 1]); }
      }
    }
    this.rows = rows; this.depth = depth; this.rowOf = new Map(rows.map((id, i) => [id, i]));
    this.canvas.style.height = `${rows.length * this.rowHeight + 8}px`;
    this.canvas.style.width = "100%";
  }
  rebuildRows() { for (const el of this.elements.values()) el.remove(); this.elements.clear(); this.render(); }
  touch(id) { this.pending = this.pending || new Set(); this.pending.add(id); }
  render() {
    const store = this.app.store; const h = this.rowHeight;
    const top = this.viewport.scrollTop, height = this.viewport.clientHeight || 600;
    const first = Math.max(0, Math.floor(top / h) - 10), last = Math.min(this.rows.length, Math.ceil((top + height) / h) + 10);
    const wanted = new Set();
    for (let i = first; i < last; i++) {
      const id = this.rows[i]; wanted.add(id);
      let el = this.elements.get(id);
      if (!el) { el = this.makeRow(id); this.elements.set(id, el); this.canvas.appendChild(el); }
      el.style.top = `${i * h}px`;
      this.fill(el, id, store);
    }
    for (const [id, el] of this.elements) if (!wanted.has(id)) { el.remove(); this.elements.delete(id); }
    this.pending = null;
    if (document.getElementById("tree-follow").checked && store.run.status === "running") this.follow();
  }
  makeRow(id) {
    const n = this.app.store.nodes[id]; const el = document.createElement("div");
    el.className = "node-row"; el.dataset.nodeId = id;
    const d = this.depth[id] || 0; el.style.paddingLeft = `${d * 1.1 + 0.3}em`;
    const kids = this.children[id].length;
    el.innerHTML = `<span class="caret">${kids ? (this.collapsed.has(id) ? "▸" : "▾") : ""}</span><span class="mark"></span>` +
      `<span class="kind">${COMPOSITE_LABEL[n.kind] ?? n.kind}</span><span class="name"></span><span class="msg"></span>`;
    el.querySelector(".name").textContent = n.kind === "skill" || n.kind === "compound" ? (n.name !== n.skill ? `${n.skill} (${n.name})` : n.skill) : `${n.kind} ${n.name !== n.kind ? n.name : ""}`;
    el.querySelector(".caret").onclick = (e) => { e.stopPropagation(); this.toggle(id); };
    el.onclick = () => this.app.select(id);
    if (this.app.selectedNode === id) el.classList.add("selected");
    return el;
  }
  fill(el, id, store) {
    const shown = store.shown(id);
    if (el.dataset.status !== shown) {
      el.dataset.status = shown;
      el.querySelector(".mark").textContent = MARK[shown] || "?";
      if (this.statusLog) this.statusLog.push([id, shown, performance.timeOrigin + performance.now()]);
    }
    const r = store.results.get(id);
    const msg = r ? (r.message || (r.failure ? `[${r.failure}]` : "")) : "";
    const m = el.querySelector(".msg"); if (m.textContent !== msg) m.textContent = msg;
  }
  toggle(id) { this.collapsed.has(id) ? this.collapsed.delete(id) : this.collapsed.add(id); this.layout(); this.rebuildRows(); }
  markSelected() { for (const [id, el] of this.elements) el.classList.toggle("selected", id === this.app.selectedNode); }
  reveal(id) { // expand its ancestors and scroll it into view
    const nodes = this.app.store.nodes; let p = nodes[id] && nodes[id].parent;
    while (p != null) { this.collapsed.delete(p); p = nodes[p].parent; }
    this.layout(); this.rebuildRows();
    const row = this.rowOf.get(id); if (row != null) this.viewport.scrollTop = Math.max(0, row * this.rowHeight - this.viewport.clientHeight / 2);
    this.markSelected();
  }
  follow() { // keep the deepest running node in view
    const store = this.app.store; let deepest = null, depth = -1;
    for (const [id, s] of store.status) if (s === "running" && this.rowOf.has(id) && (this.depth[id] || 0) > depth) { deepest = id; depth = this.depth[id]; }
    if (deepest == null) return;
    const y = this.rowOf.get(deepest) * this.rowHeight, top = this.viewport.scrollTop, h = this.viewport.clientHeight;
    if (y < top || y > top + h - this.rowHeight) { this.viewport.scrollTop = Math.max(0, y - h / 3); }
  }
}
