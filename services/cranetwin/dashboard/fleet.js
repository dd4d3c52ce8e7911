// #/ — the fleet: every twin, its sea, its state and the sway now.
import { get, qs, liveUrl } from './api.js';
import { h, clear, fmt, deg, swayMag, seaSummary, KeyedRows } from './util.js';

const PAGE = 50;
const MAX_STREAMS = 4; // browsers allow ~6 HTTP/1.1 connections per host
const lastSway = new Map(); // twin id → last known sway magnitude, rad

export function fleetPage(root, ctx) {
  let offset = 0;
  let timer = 0;
  let alive = true;
  const streams = new Map(); // twin id → EventSource

  const vessel = h('input#filter-vessel', { type: 'search', name: 'vessel', placeholder: 'any vessel', autocomplete: 'off' });
  const state = h('select#filter-state', { name: 'state' },
    h('option', { value: '', text: 'any state' }),
    h('option', { value: 'idle', text: 'idle' }),
    h('option', { value: 'running', text: 'running' }),
    h('option', { value: 'faulted', text: 'faulted' }));
  const filters = h('form.filters', { role: 'search', onsubmit: (e) => { e.preventDefault(); offset = 0; refresh(); } },
    h('label', 'Vessel ', vessel), h('label', 'State ', state));
  vessel.addEventListener('input', () => { offset = 0; refreshSoon(); });
  state.addEventListener('change', () => { offset = 0; refresh(); });

  const tbody = h('tbody');
  const rows = new KeyedRows(tbody, makeRow, updateRow); // by twin id
  const table = h('table#fleet-table.data',
    h('caption.sr-only', 'Twins'),
    h('thead', h('tr',
      h('th', { scope: 'col', text: 'Twin' }), h('th', { scope: 'col', text: 'Vessel' }),
      h('th', { scope: 'col', text: 'Model' }), h('th', { scope: 'col', text: 'Controller' }),
      h('th', { scope: 'col', text: 'State' }), h('th', { scope: 'col', text: 'Sea' }),
      h('th', { scope: 'col', text: 'Sway now' }))),
    tbody);
  const summary = h('p.muted');
  const prev = h('button', { type: 'button', text: '← Previous', onclick: () => { offset = Math.max(0, offset - PAGE); refresh(); } });
  const next = h('button', { type: 'button', text: 'Next →', onclick: () => { offset += PAGE; refresh(); } });
  const empty = h('p.empty', { hidden: true }, 'No twins match. ', h('a', { href: '#/create', text: 'Create one' }), '.');

  root.append(h('section.page.fleet',
    h('div.page-head', h('h1', 'Fleet'), filters),
    h('div.table-wrap', table), empty,
    h('div.pager', prev, summary, next)));

  let soon = 0;
  function refreshSoon() { clearTimeout(soon); soon = setTimeout(refresh, 250); }

  async function refresh() {
    clearTimeout(timer);
    try {
      const list = await get(`/twins${qs({ vessel: vessel.value.trim(), state: state.value, limit: PAGE, offset })}`);
      if (!alive) return;
      render(list);
      ctx.clearError();
    } catch (e) {
      if (alive) ctx.showError(`Fleet: ${e.message}`);
    }
    if (alive) timer = setTimeout(refresh, 2000);
  }

  function render(list) {
    const items = list.items || [];
    rows.render(items);
    // live sway for running twins on this page
    for (const [id, es] of streams) {
      const tw = items.find((t) => t.id === id);
      if (!tw || tw.state !== 'running') { es.close(); streams.delete(id); }
    }
    for (const tw of items) {
      if (tw.state === 'running' && !streams.has(tw.id) && streams.size < MAX_STREAMS) openStream(tw.id);
    }
    const total = list.total ?? items.length;
    summary.textContent = total ? `${offset + 1}–${offset + items.length} of ${total}` : '';
    prev.disabled = offset === 0;
    next.disabled = offset + items.length >= total;
    empty.hidden = items.length > 0;
  }

  function makeRow(tw) {
    const r = {
      link: h('a.twin-link', { href: `#/twins/${encodeURIComponent(tw.id)}` }),
      vessel: h('td.vessel'), model: h('td.model'), law: h('td.law'),
      state: h('td.state'), sea: h('td.sea'), sway: h('td.sway'),
      fault: h('div.fault-reason'),
    };
    r.name = h('td.name', r.link, r.fault);
    r.tr = h('tr', { dataset: { twinId: tw.id } }, r.name, r.vessel, r.model, r.law, r.state, r.sea, r.sway);
    return r;
  }

  function updateRow(r, tw) {
    r.tw = tw;
    r.link.textContent = tw.name || tw.id;
    r.vessel.textContent = tw.vessel;
    r.model.textContent = tw.model && tw.model.kind;
    r.law.textContent = (tw.controller && tw.controller.law && tw.controller.law.kind) || '—';
    r.state.textContent = tw.state;
    r.state.className = `state state-${tw.state}`;
    r.tr.classList.toggle('faulted', tw.state === 'faulted');
    r.tr.classList.toggle('running', tw.state === 'running');
    r.fault.textContent = tw.state === 'faulted' ? (tw.fault_reason || 'faulted') : '';
    r.fault.hidden = tw.state !== 'faulted';
    const sea = seaSummary(tw.motion);
    clear(r.sea).append(h('span.sea-kind', sea.kind), sea.text ? h('span.sea-text', ` ${sea.text}`) : '');
    showSway(tw.id);
  }

  function showSway(id) {
    const r = rows.get(id);
    if (!r) return;
    const running = r.tw && r.tw.state === 'running';
    if (!running && r.tw && r.tw.state === 'idle') { r.sway.textContent = '—'; r.sway.classList.remove('stale'); return; }
    // The twin's own stream (20 Hz) for the first few running twins; for
    // the others the newest state the twin's document carries (`latest`,
    // refreshed with the list every 2 s).
    let v = streams.has(id) ? lastSway.get(id) : undefined;
    if ((v === undefined || v === null) && r.tw && r.tw.latest) v = swayMag(r.tw.latest.sway_ground_rad);
    if (v === undefined || v === null) v = lastSway.get(id);
    if (v === undefined || v === null) { r.sway.textContent = '—'; return; }
    r.sway.textContent = `${fmt(deg(v), 3)}°`;
    r.sway.title = `${fmt(v, 4)} rad`;
    r.sway.classList.toggle('stale', !running);
  }

  function openStream(id) {
    const es = new EventSource(liveUrl(id));
    let pending = false;
    es.addEventListener('state', (ev) => {
      try {
        const m = JSON.parse(ev.data);
        const v = swayMag(m.sway_ground_rad);
        if (v !== null) lastSway.set(id, v);
      } catch { return; }
      if (!pending) { pending = true; requestAnimationFrame(() => { pending = false; showSway(id); }); }
    });
    es.addEventListener('run', () => refreshSoon());
    streams.set(id, es);
  }

  refresh();
  return () => {
    alive = false;
    clearTimeout(timer);
    clearTimeout(soon);
    for (const es of streams.values()) es.close();
    streams.clear();
  };
}
