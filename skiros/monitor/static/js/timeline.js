// Skill runs as bars over robot time (one lane per nesting depth), plans, re-plans and operator
// questions as marks; click a bar for its run. In a replay, a slider scrubs through the trace.
const COLORS = { running: "#f2c14e", success: "#3fae7a", failure: "#d9534f", answered: "#6b7486", idle: "#4a5160" };
const MARKS = { plan: "#5aa9ff", replan: "#b57bff", operator: "#ff9f43", end: "#d8dde6", start: "#5aa9ff", world: "#2f8f9d" };

export class Timeline {
  constructor(app, canvas) {
    this.app = app; this.canvas = canvas; this.ctx = canvas.getContext("2d"); this.scale = 40; this.lane = 16; this.hits = [];
    this.viewport = canvas.parentElement;
    canvas.onclick = (e) => this.click(e);
    new ResizeObserver(() => this.render()).observe(this.viewport);
    document.getElementById("tl-zoom-in").onclick = () => { this.scale *= 1.5; this.render(); };
    document.getElementById("tl-zoom-out").onclick = () => { this.scale /= 1.5; this.render(); };
    this.setupReplay();
  }
  render() {
    const store = this.app.store; const bars = [...store.bars.values()]; const marks = store.marks;
    let end = 1; for (const b of bars) end = Math.max(end, b.end ?? b.start); for (const m of marks) end = Math.max(end, m.t);
    const replay = store.run.replay; if (replay) end = Math.max(end, replay.duration);
    const maxDepth = bars.reduce((d, b) => Math.max(d, b.depth || 0), 0);
    const w = Math.max(this.viewport.clientWidth, 60 + end * this.scale + 40), h = Math.max(this.viewport.clientHeight - 4, 30 + (maxDepth + 1) * this.lane + 10);
    const ratio = window.devicePixelRatio || 1;
    this.canvas.width = w * ratio; this.canvas.height = h * ratio; this.canvas.style.width = `${w}px`; this.canvas.style.height = `${h}px`;
    const c = this.ctx; c.setTransform(ratio, 0, 0, ratio, 0, 0); c.clearRect(0, 0, w, h);
    const x = (t) => 40 + t * this.scale;
    c.fillStyle = "#8a93a3"; c.font = "10px system-ui";
    const step = [0.5, 1, 2, 5, 10, 20, 50, 100, 200, 600].find((s) => s * this.scale > 60) || 600;
    for (let t = 0; t <= end + step; t += step) { c.fillRect(x(t), 14, 1, h); c.fillText(`${t}s`, x(t) + 2, 10); }
    this.hits = [];
    const now = store.run.sim_time || 0;
    for (const b of bars) {
      const status = b.answered && b.status === "failure" ? "answered" : b.status;
      const y = 20 + (b.depth || 0) * this.lane; const x0 = x(b.start); const x1 = Math.max(x0 + 2, x(b.end ?? Math.max(b.start, replay ? replay.t : now)));
      c.fillStyle = COLORS[status] || "#888"; c.fillRect(x0, y, x1 - x0, this.lane - 3);
      if (x1 - x0 > 40) { c.fillStyle = "#101217"; c.fillText((b.name || b.skill || "").slice(0, Math.floor((x1 - x0) / 6)), x0 + 3, y + 10); }
      if (this.app.selectedBar && this.app.selectedBar.key === b.key) { c.strokeStyle = "#fff"; c.strokeRect(x0, y, x1 - x0, this.lane - 3); }
      this.hits.push([x0, y, x1, y + this.lane - 3, b]);
    }
    for (const m of marks) {
      c.fillStyle = MARKS[m.kind] || "#aaa"; c.fillRect(x(m.t), 14, 2, h);
      if (m.kind === "replan" || m.kind === "operator" || m.kind === "plan") c.fillText(m.kind === "operator" ? "operator" : m.kind, x(m.t) + 3, h - 4);
    }
    if (replay) { c.fillStyle = "#ffffff"; c.fillRect(x(replay.t), 0, 2, h); }
    this.canvas.dataset.bars = bars.length; this.canvas.dataset.marks = marks.length;
  }
  click(e) {
    const r = this.canvas.getBoundingClientRect(); const px = e.clientX - r.left, py = e.clientY - r.top;
    const hit = this.hits.find(([x0, y0, x1, y1]) => px >= x0 && px <= x1 && py >= y0 && py <= y1);
    if (hit) { this.app.selectBar(hit[4]); this.render(); }
  }
  setupReplay() {
    const slider = document.getElementById("replay-slider"); let pending = null, busy = false;
    const seek = async (fields) => {
      if (busy) { pending = fields; return; }
      busy = true;
      try { await this.app.send("seek", fields); } catch (err) { /* said by the app */ }
      busy = false; if (pending) { const p = pending; pending = null; seek(p); }
    };
    slider.oninput = () => { const r = this.app.store.run.replay; if (r) seek({ t: (slider.value / 1000) * r.duration }); };
    document.getElementById("replay-back").onclick = () => { const r = this.app.store.run.replay; if (r) seek({ events: Math.max(0, r.events - 1) }); };
    document.getElementById("replay-fwd").onclick = () => { const r = this.app.store.run.replay; if (r) seek({ events: r.events + 1 }); };
    document.getElementById("replay-play").onclick = () => {
      if (this.playing) { clearInterval(this.playing); this.playing = null; return; }
      this.playing = setInterval(() => { const r = this.app.store.run.replay; if (!r || r.t >= r.duration) { clearInterval(this.playing); this.playing = null; return; } seek({ t: r.t + 0.25 }); }, 100);
    };
  }
  updateReplay(replay) {
    if (!replay) return;
    const slider = document.getElementById("replay-slider");
    if (document.activeElement !== slider) slider.value = replay.duration ? Math.round((replay.t / replay.duration) * 1000) : 0;
    document.getElementById("replay-time").textContent = `${replay.t.toFixed(2)} / ${replay.duration.toFixed(2)} s · ${replay.name || ""}`;
  }
}
