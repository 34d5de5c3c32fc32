// Small DOM helpers shared by the panels.
export function esc(text) {
  return String(text ?? "").replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[c]);
}
export function value(v) { return typeof v === "string" ? v : JSON.stringify(v); }
export function kv(pairs) {
  return `<div class="kv">${pairs.filter(([, v]) => v !== undefined && v !== null && v !== "").map(([k, v]) => `<span>${esc(k)}</span><span>${v}</span>`).join("")}</div>`;
}
export function fmtPose(p) {
  if (!p) return "";
  const deg = (q) => { // roll, pitch, yaw from (x, y, z, w)
    const [x, y, z, w] = q;
    const r = Math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
    const pi = Math.asin(Math.max(-1, Math.min(1, 2 * (w * y - z * x))));
    const ya = Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
    return [r, pi, ya].map((a) => (a * 180 / Math.PI).toFixed(1)).join(", ");
  };
  return `xyz (${p.slice(0, 3).map((v) => v.toFixed(3)).join(", ")}) rpy (${deg(p.slice(3))})°`;
}
