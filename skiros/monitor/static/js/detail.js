// The selected node (or timeline bar): kind, skill, parameters as grounded, the last result, and
// each pre-/hold-/post-condition with its outcome.
import { esc, kv, value } from "./util.js";

export class DetailPanel {
  constructor(app, el) { this.app = app; this.el = el; }
  render() {
    const { app } = this; const store = app.store;
    const bar = app.selectedBar; const id = app.selectedNode;
    if (id == null || !store.nodes[id]) { this.el.innerHTML = bar ? this.barHtml(bar) : ""; return; }
    const n = store.nodes[id]; const r = store.results.get(id); const shown = store.shown(id);
    let html = `<div><b>${esc(n.skill || n.kind)}</b> <span class="dim">${esc(n.name)}</span> · <span class="status-${shown}" data-detail-status="${shown}">${shown}</span></div>`;
    html += kv([["node", `#${n.id} (${esc(n.kind)})`], ["options", n.options ? esc(JSON.stringify(n.options)) : ""],
      ["remap", n.remap && Object.keys(n.remap).length ? esc(JSON.stringify(n.remap)) : ""]]);
    if (n.parameters && n.parameters.length) {
      const params = (r && r.params) || {};
      html += `<h4>parameters</h4>` + kv(n.parameters.map((p) => [`${p.name} (${p.usage})`,
        `<code>${esc(value(params[p.name] ?? (n.given || {})[p.name] ?? ""))}</code> <span class="dim">${esc(p.type)}</span>`]));
    }
    if (r) {
      html += `<h4>last run</h4>` + kv([["status", esc(r.answered ? "check answered no" : r.status)], ["message", esc(r.message)],
        ["failure", esc(r.failure || "")], ["handled by", r.handled_by ? esc(`the ${r.handled_by.kind} '${r.handled_by.node}'`) : ""],
        ["time", r.started_at != null ? `${Number(r.started_at).toFixed(3)} s${r.ended_at != null ? ` – ${Number(r.ended_at).toFixed(3)} s` : ""}` : ""],
        ["elements", esc((r.elements || []).join(", "))]]);
      if (r.changes && r.changes.length) html += `<h4>world-model changes</h4><div>${r.changes.map(esc).join("<br>")}</div>`;
    }
    if (n.conditions) {
      const checks = (r && r.checks) || {};
      for (const when of ["pre", "hold", "post"]) {
        const list = n.conditions[when] || []; if (!list.length) continue;
        html += `<h4>${when}-conditions</h4><ul class="checks">${list.map((c, i) => {
          const o = (checks[when] || [])[i] || "unchecked"; return `<li class="check-${o}" data-check="${when}-${i}" data-outcome="${o}">${esc(c)}</li>`; }).join("")}</ul>`;
      }
    }
    if (bar) html += `<h4>timeline bar</h4>` + this.barHtml(bar);
    this.el.innerHTML = html;
  }
  barHtml(bar) {
    let html = kv([["skill", esc(bar.skill)], ["node", esc(bar.name)], ["status", esc(bar.answered ? "check answered no" : bar.status)],
      ["start", `${bar.start.toFixed(3)} s`], ["end", bar.end != null ? `${bar.end.toFixed(3)} s` : "running"],
      ["message", esc(bar.message || "")], ["params", esc(JSON.stringify(bar.params || {}))]]);
    if (bar.changes && bar.changes.length) html += `<div>${bar.changes.map(esc).join("<br>")}</div>`;
    return html;
  }
}
