// Start, pause, resume, preempt; run a task file or one skill; answer the operator; open a trace.
import { esc } from "./util.js";

export class Controls {
  constructor(app) {
    this.app = app; const $ = (id) => document.getElementById(id);
    const act = (type, fields) => app.send(type, fields).catch(() => {});
    $("btn-start").onclick = () => {
      if (app.store.run.status === "ready") { act("start"); return; }
      const f = app.store.header.file || this.loadedFile; if (f) act("start_task", { file: f }); else $("file-dialog").showModal();
    };
    $("btn-pause").onclick = () => act("pause");
    $("btn-resume").onclick = () => act("resume");
    $("btn-preempt").onclick = () => act("preempt");
    $("btn-run-file").onclick = () => $("file-dialog").showModal();
    $("file-cancel").onclick = () => $("file-dialog").close();
    $("file-go").onclick = () => { $("file-dialog").close(); this.loadedFile = $("file-path").value; act("start_task", { file: $("file-path").value }); };
    $("btn-run-skill").onclick = () => this.openSkills();
    $("skill-cancel").onclick = () => $("skill-dialog").close();
    $("skill-select").onchange = () => this.showParams();
    $("skill-go").onclick = () => this.runSkill();
    $("prompt-continue").onclick = () => this.answer("continue");
    $("prompt-abort").onclick = () => this.answer("abort");
    $("trace-file").onchange = (e) => this.openTrace(e.target.files[0]);
  }
  update() {
    const run = this.app.store.run; const live = this.app.mode !== "replay"; const $ = (id) => document.getElementById(id);
    const running = run.status === "running" || run.status === "paused";
    $("btn-start").disabled = !live || running || !(this.app.store.header.file || run.status === "ready");
    $("btn-pause").disabled = !live || !running || run.paused;
    $("btn-resume").disabled = !live || !run.paused;
    $("btn-preempt").disabled = !live || !running;
    $("btn-run-skill").disabled = !live || running;
    $("btn-run-file").disabled = running;
    const prompt = [...this.app.store.prompts.values()][0]; const dialog = $("prompt-dialog");
    if (prompt && live) {
      this.prompt = prompt; $("prompt-kind").textContent = `${prompt.kind}${prompt.element ? ` · ${prompt.element}` : ""}`;
      $("prompt-message").textContent = prompt.message; if (!dialog.open) dialog.show();
    } else if (dialog.open) dialog.close();
  }
  answer(answer) {
    const p = this.prompt; if (!p) return;
    document.getElementById("prompt-dialog").close();
    this.app.send("answer", { prompt: p.id, answer }).catch(() => {});
  }
  async openSkills() {
    try {
      const reply = await this.app.send("skills"); this.skills = reply.skills;
      const sel = document.getElementById("skill-select");
      sel.innerHTML = this.skills.map((s, i) => `<option value="${i}">${esc(s.skill)} — ${esc(s.label || "")}</option>`).join("");
      this.showParams(); document.getElementById("skill-dialog").showModal();
    } catch (err) { /* said */ }
  }
  showParams() {
    const s = this.skills[document.getElementById("skill-select").value]; if (!s) return;
    document.getElementById("skill-comment").textContent = s.comment || "";
    document.getElementById("skill-params").innerHTML = s.parameters.map((p) =>
      `<label>${esc(p.name)} <input data-param="${esc(p.name)}" placeholder="${esc(p.type)} · ${esc(p.usage)}" value="${p.default != null ? esc(p.default) : ""}"></label>`).join("");
  }
  runSkill() {
    const s = this.skills[document.getElementById("skill-select").value]; const params = {};
    for (const input of document.querySelectorAll("#skill-params input")) {
      const v = input.value.trim(); if (!v) continue;
      params[input.dataset.param] = /^-?\d+(\.\d+)?$/.test(v) ? Number(v) : v === "true" ? true : v === "false" ? false : v;
    }
    document.getElementById("skill-dialog").close();
    this.app.send("start_skill", { skill: s.skill, params }).catch(() => {});
  }
  async openTrace(file) {
    if (!file) return;
    const res = await fetch(`/api/trace?token=${encodeURIComponent(this.app.token)}&name=${encodeURIComponent(file.name)}`, { method: "POST", body: await file.text() });
    const body = await res.json();
    if (!res.ok) this.app.say(body.error, true); else this.app.say(`replaying ${body.name}: ${body.events} events, ${body.duration.toFixed(1)} s`);
  }
}
