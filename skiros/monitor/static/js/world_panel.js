// The world model: the spatial tree (expand/collapse, search by name or class), an element's
// type, properties, relations and pose, hypotheses; changes flash as they commit.
import { esc, kv, fmtPose, value } from "./util.js";

export class WorldPanel {
  constructor(app) {
    this.app = app; this.treeEl = document.getElementById("world-tree"); this.detailEl = document.getElementById("world-detail");
    this.collapsed = new Set(); this.search = document.getElementById("world-search");
    this.search.oninput = () => this.render(new Set());
    this.treeEl.onclick = (e) => {
      const row = e.target.closest("[data-element]"); if (!row) return;
      if (e.target.classList.contains("caret")) { const id = row.dataset.element; this.collapsed.has(id) ? this.collapsed.delete(id) : this.collapsed.add(id); this.render(new Set()); return; }
      this.select(row.dataset.element);
    };
  }
  render(changed) {
    const els = this.app.store.elements; const q = this.search.value.trim().toLowerCase();
    const kids = new Map(); const roots = [];
    for (const e of els.values()) { if (e.parent && els.has(e.parent)) { if (!kids.has(e.parent)) kids.set(e.parent, []); kids.get(e.parent).push(e); } else roots.push(e); }
    const matches = (e) => !q || e.id.toLowerCase().includes(q) || (e.label || "").toLowerCase().includes(q) || (e.type || "").toLowerCase().includes(q);
    const keep = new Set();
    if (q) for (const e of els.values()) if (matches(e)) { let x = e; while (x && !keep.has(x.id)) { keep.add(x.id); x = els.get(x.parent); } }
    const parts = [];
    const walk = (e, d) => {
      if (q && !keep.has(e.id)) return;
      const children = (kids.get(e.id) || []).sort((a, b) => a.id.localeCompare(b.id));
      const open = !this.collapsed.has(e.id) || q;
      parts.push(`<div class="el${changed.has(e.id) ? " flash" : ""}${e.id === this.selected ? " selected" : ""}" data-element="${esc(e.id)}" style="padding-left:${d}em">` +
        `<span class="caret">${children.length ? (open ? "▾" : "▸") : "·"}</span> ${esc(e.label || e.id)} <span class="t">${esc(e.id)} · ${esc(e.type || "")}</span></div>`);
      if (open) for (const c of children) walk(c, d + 1);
    };
    const spatial = roots.filter((e) => e.pose || kids.has(e.id)).sort((a, b) => a.id.localeCompare(b.id));
    const other = roots.filter((e) => !(e.pose || kids.has(e.id))).sort((a, b) => a.id.localeCompare(b.id));
    for (const r of spatial) walk(r, 0);
    if (other.length) { parts.push(`<div class="dim">not in the spatial tree</div>`); for (const r of other) walk(r, 0); }
    this.treeEl.innerHTML = parts.join("");
    document.getElementById("world-count").textContent = `${els.size} elements`;
    if (this.selected && changed.has(this.selected)) this.select(this.selected);
  }
  async select(id) {
    this.selected = id;
    for (const r of this.treeEl.querySelectorAll(".el")) r.classList.toggle("selected", r.dataset.element === id);
    try {
      const reply = await this.app.send("element", { id });
      this.detailEl.innerHTML = this.detailHtml(reply.element);
    } catch (err) { this.detailEl.innerHTML = `<span class="dim">${esc(err.message)}</span>`; }
    if (this.app.scene) this.app.scene.highlight(id);
  }
  detailHtml(e) {
    const props = Object.entries(e.properties || {}).filter(([p]) => !/skiros:(position|orientation)/.test(p));
    return `<div><b>${esc(e.label || e.id)}</b> <span class="dim">${esc(e.id)}</span></div>` +
      kv([["type", esc(e.type) + (e.class_label ? ` <span class="dim">(${esc(e.class_label)})</span>` : "")], ["types", esc(e.types.join(", "))],
        ["parent", e.parent ? `${esc(e.parent)} <span class="dim">${esc(e.relation)}</span>` : ""], ["pose", esc(fmtPose(e.pose))],
        ["size", e.size ? esc(e.size.map((v) => v.toFixed(3)).join(" × ")) : ""], ["template", esc(e.template || "")], ["mesh", esc(e.mesh || "")]]) +
      `<h4>properties</h4>` + kv(props.map(([p, v]) => [p, esc(v.map(value).join(", "))])) +
      `<h4>relations</h4>` + kv(e.relations.map(([p, o]) => [p, `<a href="#" data-goto="${esc(o)}">${esc(o)}</a>`])) +
      (e.incoming.length ? `<h4>incoming</h4>` + kv(e.incoming.map(([s, p]) => [p, `<a href="#" data-goto="${esc(s)}">${esc(s)}</a>`])) : "");
  }
  renderHypotheses() {
    const hs = this.app.store.hypotheses; const el = document.getElementById("hypotheses");
    if (!hs.length) { el.innerHTML = `<span class="dim">no hypotheses in the world model</span>`; return; }
    el.innerHTML = hs.map((h) => `<div class="hyp" data-hypothesis="${esc(h.id)}"><b>${esc(h.label || h.id)}</b> <span class="dim">${esc(h.id)}</span> · ${esc(h.state || "")}` +
      (h.confidence != null ? ` · confidence ${Number(h.confidence).toFixed(2)}` : "") +
      kv([["about", esc(h.about.join(", "))], ["alternatives", esc(h.alternatives.join(", "))],
        ["associations", h.associations.map(([a, m, o]) => `${esc(m)} → ${esc(o)}`).join("<br>")]]) + `</div>`).join("");
  }
}
document.addEventListener("click", (e) => { const a = e.target.closest("[data-goto]"); if (a) { e.preventDefault(); window.monitor.selectElement(a.dataset.goto); } });
