// Small DOM and formatting helpers.

// h('div.a.b#id', {attrs}, children...): an element. Attribute values of
// false/null/undefined are skipped; `on*` functions become listeners;
// `text` sets textContent.
export function h(tag, attrs, ...children) {
  const m = /^([a-z0-9-]+)?((?:[.#][\w-]+)*)$/i.exec(tag);
  const el = document.createElement((m && m[1]) || 'div');
  if (m && m[2]) {
    for (const part of m[2].match(/[.#][\w-]+/g)) {
      if (part[0] === '.') el.classList.add(part.slice(1)); else el.id = part.slice(1);
    }
  }
  if (attrs && (typeof attrs !== 'object' || attrs instanceof Node || Array.isArray(attrs))) {
    children.unshift(attrs);
    attrs = null;
  }
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === false || v === null || v === undefined) continue;
    if (k.startsWith('on') && typeof v === 'function') el.addEventListener(k.slice(2), v);
    else if (k === 'text') el.textContent = v;
    else if (k === 'class') el.className = v;
    else if (k === 'dataset') Object.assign(el.dataset, v);
    else if (k === 'value' && 'value' in el) el.value = v;
    else el.setAttribute(k, v === true ? '' : String(v));
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const c of children) {
    if (c === null || c === undefined || c === false) continue;
    if (Array.isArray(c)) append(el, c);
    else el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
}

const SVGNS = 'http://www.w3.org/2000/svg';
export function s(tag, attrs = {}) {
  const el = document.createElementNS(SVGNS, tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === null || v === undefined) continue;
    if (k === 'class') el.setAttribute('class', v);
    else if (k === 'text') el.textContent = v;
    else el.setAttribute(k, String(v));
  }
  return el;
}

export function clear(el) { while (el.firstChild) el.removeChild(el.firstChild); return el; }

// A number for people: `digits` significant digits, no exponent for
// ordinary magnitudes.
export function fmt(v, digits = 3) {
  if (v === null || v === undefined || Number.isNaN(v)) return '—';
  if (typeof v !== 'number') return String(v);
  if (!Number.isFinite(v)) return v > 0 ? '∞' : '−∞';
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e6 || a < 1e-3) return v.toExponential(digits - 1).replace('-', '−');
  const decimals = Math.max(0, digits - 1 - Math.floor(Math.log10(a)));
  return v.toFixed(Math.min(decimals, 6)).replace('-', '−');
}

export const deg = (rad) => (rad * 180) / Math.PI;

// "0.052 rad (2.98°)"
export function fmtRad(rad, digits = 3) {
  if (rad === null || rad === undefined || !Number.isFinite(rad)) return '—';
  return `${fmt(rad, digits)} rad (${fmt(deg(rad), 3)}°)`;
}

export function fmtUnit(v, unit) {
  if (unit === 'rad') return fmtRad(v);
  if (v === null || v === undefined || !Number.isFinite(v)) return '—';
  return unit ? `${fmt(v)} ${unit}` : fmt(v);
}

export function shortId(id) { return id ? String(id).slice(0, 8) : '—'; }

export function fmtTime(iso) {
  if (!iso) return '—';
  const d = new Date(iso);
  return Number.isNaN(d.getTime()) ? iso : d.toLocaleString();
}

// The largest swing magnitude of a sway_ground_rad pair.
export function swayMag(sw) {
  if (!Array.isArray(sw)) return null;
  const a = Number.isFinite(sw[0]) ? sw[0] : 0;
  const b = Number.isFinite(sw[1]) ? sw[1] : 0;
  if (!Number.isFinite(sw[0]) && !Number.isFinite(sw[1])) return null;
  return Math.hypot(a, b);
}

// A one-line summary of a twin's motion source.
export function seaSummary(motion) {
  if (!motion) return { kind: 'still', text: '' };
  const kind = motion.kind || '?';
  let text = '';
  try {
    if (kind === 'regular') {
      const w = motion.waves || {};
      text = Object.entries(w).filter(([, comps]) => comps && (!Array.isArray(comps) || comps.length)).map(([dof, comps]) => {
        const list = Array.isArray(comps) ? comps : [comps];
        const c = list[0] || {};
        const amp = c.amplitude;
        const om = c.angular_frequency_rad_s;
        const unit = dof === 'heave' || dof === 'surge' || dof === 'sway' ? 'm' : (dof.match(/roll|pitch|yaw/) ? '°' : '');
        const a = unit === '°' ? fmt(deg(amp), 2) : fmt(amp, 2);
        const period = om ? ` T ${fmt((2 * Math.PI) / om, 3)} s` : '';
        return `${dof} ${a}${unit === '°' ? '°' : ' ' + unit}${period}${list.length > 1 ? ` +${list.length - 1}` : ''}`;
      }).join(', ');
    } else if (kind === 'irregular') {
      const sea = motion.sea || {};
      if (sea.sea_state !== undefined) text = `sea state ${sea.sea_state}`;
      else if (sea.spectrum) {
        const sp = sea.spectrum;
        text = `${sp.kind || ''} Hs ${fmt(sp.hs_m, 2)} m Tp ${fmt(sp.tp_s, 2)} s`;
      }
      if (sea.heading_rad !== undefined) text += `, heading ${fmt(deg(sea.heading_rad), 3)}°`;
      if (sea.vessel) text += `, ${typeof sea.vessel === 'string' ? sea.vessel : 'RAO table'}`;
    } else if (kind === 'zenoh') {
      text = motion.key || 'default key';
    } else if (kind === 'rest') {
      text = 'pushed feed';
    } else if (kind === 'replay') {
      text = `${(motion.samples || []).length} samples`;
    } else if (kind === 'recorded') {
      text = `run ${shortId(motion.run_id)}`;
    }
  } catch { /* odd shapes: kind only */ }
  return { kind, text };
}

export function debounce(fn, ms) {
  let t = 0;
  return (...a) => { clearTimeout(t); t = setTimeout(() => fn(...a), ms); };
}

// Table rows kept by id and updated in place, so that a refresh neither
// takes the focus from a link nor reorders what the reader is on.
// `make(item)` builds a row's parts ({tr, ...}); `update(parts, item)`
// fills them. `render(items)` puts the rows in the items' order and drops
// the rest.
export class KeyedRows {
  constructor(tbody, make, update) {
    this.tbody = tbody;
    this.make = make;
    this.update = update;
    this.rows = new Map();
  }

  get(id) {
    return this.rows.get(id);
  }

  render(items) {
    const seen = new Set();
    items.forEach((item, i) => {
      seen.add(item.id);
      let row = this.rows.get(item.id);
      if (!row) { row = this.make(item); this.rows.set(item.id, row); }
      this.update(row, item);
      const at = this.tbody.children[i];
      if (at !== row.tr) this.tbody.insertBefore(row.tr, at || null);
    });
    for (const [id, row] of this.rows) if (!seen.has(id)) { row.tr.remove(); this.rows.delete(id); }
  }
}
