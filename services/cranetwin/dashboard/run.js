// #/runs/{id} — a run: status, metrics, trajectory plots with zoom, CSV,
// and a way into the comparison.
import { get, post, del, qs, csvUrl } from './api.js';
import { h, clear, fmt, shortId, fmtTime } from './util.js';
import { Plot, rowSeries } from './plot.js';

const MAX_POINTS = 1500;

// The run's plotted channels: each main channel with the ones drawn beside
// it (a coordinate with its reference).
export function channelGroups(columns) {
  const cols = new Set(columns);
  const groups = [];
  for (const c of columns) {
    if (c === 't_s' || c.endsWith('_dot') || c.endsWith('_ref')) continue;
    const members = [c];
    if (cols.has(`${c}_ref`)) members.push(`${c}_ref`);
    groups.push({ channel: c, members });
  }
  return groups;
}

export function runLabel(run) {
  const law = (run.metrics && run.metrics.controller)
    || (run.scenario && run.scenario.controller && run.scenario.controller.law && run.scenario.controller.law.kind) || '';
  return `${shortId(run.id)}${law ? ` ${law}` : ''}`;
}

export function runPage(root, ctx, id) {
  let alive = true;
  let poll = 0;
  let run = null;
  let groups = [];
  let plots = [];
  let zoom = null; // [from, to] or null
  let fetchSeq = 0;
  const enc = encodeURIComponent(id);

  const status = h('span#run-status.big-state', { text: '…' });
  const progress = h('progress', { max: 1, value: 0, 'aria-label': 'progress' });
  const progText = h('span.sub');
  const meta = h('dl.meta');
  const fault = h('p.fault-reason', { hidden: true });
  const metricsTable = h('table#metrics-table.data.metrics');
  const metricsNote = h('p.muted', { text: 'Metrics appear when the run has ended.' });
  const plotsBox = h('div.run-plots');
  const zoomReset = h('button#zoom-reset', { type: 'button', text: 'Reset zoom', disabled: true, onclick: () => { zoom = null; loadTrajectory(); } });
  const zoomInfo = h('span.sub', { text: 'Drag across a plot to zoom in.' });
  const download = h('a#download-csv.button', { href: csvUrl(id), download: `run-${id}.csv`, text: 'Download CSV' });
  const cmpInput = h('input#compare-input', { type: 'text', name: 'compare', placeholder: 'other run ids, comma-separated', size: 40 });
  const cmpGo = h('button#compare-go', { type: 'submit', text: 'Compare' });
  const cmpForm = h('form.compare-form', { onsubmit: (e) => {
    e.preventDefault();
    const others = cmpInput.value.split(/[\s,]+/).map((x) => x.trim()).filter(Boolean).filter((x) => x !== id);
    ctx.go(`#/compare?runs=${[id, ...others].map(encodeURIComponent).join(',')}`);
  } }, h('label', { for: 'compare-input', text: 'Compare with ' }), cmpInput, cmpGo);
  const cancel = h('button#cancel-this-run.danger', { type: 'button', text: 'Cancel run', hidden: true, onclick: async () => {
    try { await post(`/runs/${enc}/cancel`); refresh(); } catch (e) { ctx.showError(`Cancel: ${e.message}`); }
  } });
  // An ended run goes with its samples (DELETE /runs/{id}); the service
  // refuses it while a twin replays the run's feed, and says which.
  const remove = h('button#delete-this-run.danger', { type: 'button', text: 'Delete run', hidden: true, onclick: async () => {
    if (!window.confirm(`Delete run ${shortId(id)} with its samples?`)) return;
    remove.disabled = true;
    try {
      await del(`/runs/${enc}`);
      ctx.go(run && run.twin_id && !run.twin_deleted ? `#/twins/${encodeURIComponent(run.twin_id)}` : '#/');
    } catch (e) { ctx.showError(`Delete: ${e.message}`); remove.disabled = false; }
  } });
  const twinLink = h('span');

  root.append(h('section.page.run',
    h('div.page-head', h('div', h('h1', `Run ${shortId(id)}`), meta), twinLink),
    h('div.readouts',
      h('div.readout', h('span.label', 'Status'), status),
      h('div.readout', h('span.label', 'Progress'), progress, progText),
      h('div.readout.actions', download, cancel, remove)),
    fault,
    h('section.card', h('h2', 'Trajectory'), h('div.row', zoomReset, zoomInfo), plotsBox),
    h('section.card', h('h2', 'Compare'), cmpForm),
    h('section.card', h('h2', 'Metrics'), metricsNote, h('div.table-wrap', metricsTable))));

  async function refresh() {
    clearTimeout(poll);
    try {
      const r = await get(`/runs/${enc}`);
      if (!alive) return;
      const ended = run && run.status === 'running' && r.status !== 'running';
      const first = !run;
      run = r;
      render();
      if (first) setupPlots();
      if (first || ended || r.status === 'running') loadTrajectory();
      ctx.clearError();
    } catch (e) {
      if (alive) ctx.showError(e.status === 404 ? `No run ${id}` : `Run: ${e.message}`);
      if (e.status === 404) return;
    }
    if (alive && (!run || run.status === 'running')) poll = setTimeout(refresh, 1000);
  }

  function render() {
    const r = run;
    status.textContent = r.status;
    status.className = `big-state status-${r.status}`;
    progress.value = Math.min(1, r.progress || 0);
    progText.textContent = `${fmt(r.simulated_s)} / ${fmt(r.duration_s)} s, ${r.sample_count} samples`;
    cancel.hidden = r.status !== 'running';
    remove.hidden = r.status === 'running' || r.status === 'queued';
    clear(meta).append(
      h('dt', 'Kind'), h('dd', r.kind),
      h('dt', 'Pace'), h('dd', r.pace),
      h('dt', 'Model'), h('dd', (r.metrics && r.metrics.model) || (r.scenario && r.scenario.model && r.scenario.model.kind) || '—'),
      h('dt', 'Controller'), h('dd', runLabel(r).split(' ').slice(1).join(' ') || '—'),
      h('dt', 'Started'), h('dd', fmtTime(r.created_at)),
      h('dt', 'Ended'), h('dd', fmtTime(r.finished_at)),
      h('dt', 'Id'), h('dd.mono', r.id));
    clear(twinLink);
    if (r.twin_id && !r.twin_deleted) twinLink.append(h('a', { href: `#/twins/${encodeURIComponent(r.twin_id)}`, text: '← Twin' }));
    else if (r.twin_deleted) twinLink.append(h('span.muted', { text: r.twin_id ? `Twin ${shortId(r.twin_id)} deleted` : 'Twin deleted' }));
    fault.hidden = !r.fault_reason;
    fault.textContent = r.fault_reason ? `Fault: ${r.fault_reason}` : '';
    renderMetrics(metricsTable, r.metrics);
    metricsNote.hidden = !!r.metrics;
  }

  function setupPlots() {
    groups = channelGroups(run.columns || []);
    clear(plotsBox);
    for (const p of plots) p.destroy();
    plots = groups.map((g) => {
      const el = h('div.run-plot', { dataset: { channel: g.channel } });
      plotsBox.append(el);
      return new Plot(el, { title: g.channel, yLabel: unitOf(g.channel), height: 180, onZoom: (a, b) => { zoom = [a, b]; loadTrajectory(); } });
    });
  }

  async function loadTrajectory() {
    if (!groups.length) return;
    const seq = ++fetchSeq;
    const channels = [...new Set(groups.flatMap((g) => g.members))];
    const q = { channels: channels.join(','), max_points: MAX_POINTS };
    if (zoom) { q.from = zoom[0]; q.to = zoom[1]; }
    try {
      const tr = await get(`/runs/${enc}/trajectory${qs(q)}`);
      if (!alive || seq !== fetchSeq) return;
      const idx = new Map(tr.columns.map((c, i) => [c, i]));
      groups.forEach((g, k) => {
        plots[k].setSeries(g.members.filter((c) => idx.has(c)).map((c) => rowSeries(tr.rows, idx.get(c), c)));
        plots[k].setXRange(zoom ? zoom.slice() : null);
      });
      zoomReset.disabled = !zoom;
      zoomInfo.textContent = zoom
        ? `Window ${fmt(zoom[0], 4)}–${fmt(zoom[1], 4)} s: ${tr.rows.length} of ${tr.total_in_window} samples${tr.decimated ? ' (decimated)' : ''}.`
        : `${tr.rows.length} of ${tr.total_in_window} samples${tr.decimated ? ' (decimated)' : ''}. Drag across a plot to zoom in.`;
    } catch (e) { ctx.showError(`Trajectory: ${e.message}`); }
  }

  refresh();
  return () => { alive = false; clearTimeout(poll); for (const p of plots) p.destroy(); };
}

export function unitOf(channel) {
  if (/_rad$|theta|phi|beta|alpha|delta\d?$/.test(channel)) return 'rad';
  if (channel.startsWith('u_')) return 'N or N·m';
  return '';
}

// Metrics, generically: scalars as key/value rows; arrays of objects as
// sub-tables (one row per element, nested objects flattened a.b); objects
// as sections.
export function renderMetrics(table, metrics) {
  clear(table);
  if (!metrics || typeof metrics !== 'object') return;
  const scalars = [];
  const sections = [];
  for (const [k, v] of Object.entries(metrics)) {
    if (v === null || typeof v !== 'object') scalars.push([k, v]);
    else sections.push([k, v]);
  }
  const body = (name, head, rows) => {
    const tb = h('tbody');
    tb.append(h('tr.section', h('th', { colspan: Math.max(2, head.length), scope: 'colgroup', text: name })));
    if (head.length) tb.append(h('tr.colhead', head.map((c) => h('th', { scope: 'col', text: c }))));
    for (const r of rows) tb.append(h('tr', r.map((c, i) => (i === 0 ? h('th', { scope: 'row', text: c }) : h('td', { text: c })))));
    table.append(tb);
  };
  if (scalars.length) body('summary', [], scalars.map(([k, v]) => [k, cell(v)]));
  for (const [name, v] of sections) {
    if (Array.isArray(v)) {
      if (!v.length) { body(name, [], [['—', 'none']]); continue; }
      if (v.every((x) => x && typeof x === 'object' && !Array.isArray(x))) {
        const flat = v.map((x) => flatten(x));
        const all = [...new Set(flat.flatMap((f) => Object.keys(f)))];
        const keys = all.filter((k) => !all.some((o) => o.startsWith(`${k}.`)));
        const first = keys.includes('name') ? 'name' : keys[0];
        const head = [first, ...keys.filter((k) => k !== first)];
        body(name, head, flat.map((f) => head.map((k) => cell(f[k]))));
      } else {
        body(name, [], [[name, v.map(cell).join(', ')]]);
      }
    } else {
      const flat = flatten(v);
      body(name, [], Object.entries(flat).map(([k, x]) => [k, cell(x)]));
    }
  }
}

function flatten(o, prefix = '', out = {}) {
  for (const [k, v] of Object.entries(o)) {
    const key = prefix ? `${prefix}.${k}` : k;
    if (v && typeof v === 'object' && !Array.isArray(v)) flatten(v, key, out);
    else out[key] = v;
  }
  return out;
}

function cell(v) {
  if (v === null || v === undefined) return '—';
  if (typeof v === 'number') return fmt(v, 4);
  if (Array.isArray(v)) {
    if (v.length > 12) return `[${v.slice(0, 12).map(cell).join(', ')}, … ${v.length} values]`;
    return `[${v.map(cell).join(', ')}]`;
  }
  if (typeof v === 'object') return JSON.stringify(v);
  return String(v);
}
