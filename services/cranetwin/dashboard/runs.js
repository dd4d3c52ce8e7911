// #/runs — every run the service keeps, newest first (GET /runs): the
// transfers of every twin, those of deleted twins, and the simulations;
// filtered by status (after a crash: `interrupted`) and kind.
import { get, qs } from './api.js';
import { h, clear, fmt, shortId, fmtTime, KeyedRows } from './util.js';
import { runLabel } from './run.js';

const PAGE = 50;
const STATUSES = ['running', 'finished', 'faulted', 'cancelled', 'stopped', 'interrupted'];

export function runsPage(root, ctx, params) {
  let offset = 0;
  let timer = 0;
  let alive = true;

  const status = h('select#runs-status', { name: 'status' },
    h('option', { value: '', text: 'any status' }),
    ...STATUSES.map((s) => h('option', { value: s, text: s })));
  const kind = h('select#runs-kind', { name: 'kind' },
    h('option', { value: '', text: 'any kind' }),
    h('option', { value: 'transfer', text: 'transfer' }),
    h('option', { value: 'simulation', text: 'simulation' }));
  status.value = STATUSES.includes(params.get('status')) ? params.get('status') : '';
  const filters = h('form.filters', { role: 'search', onsubmit: (e) => { e.preventDefault(); offset = 0; refresh(); } },
    h('label', 'Status ', status), h('label', 'Kind ', kind));
  for (const s of [status, kind]) s.addEventListener('change', () => { offset = 0; refresh(); });

  const tbody = h('tbody');
  const table = h('table#runs-table.data',
    h('caption.sr-only', 'Runs'),
    h('thead', h('tr',
      h('th', { scope: 'col', text: 'Run' }), h('th', { scope: 'col', text: 'Kind' }),
      h('th', { scope: 'col', text: 'Twin' }), h('th', { scope: 'col', text: 'Status' }),
      h('th', { scope: 'col', text: 'Simulated' }), h('th', { scope: 'col', text: 'Started' }))),
    tbody);
  const summary = h('p.muted');
  const prev = h('button', { type: 'button', text: '← Previous', onclick: () => { offset = Math.max(0, offset - PAGE); refresh(); } });
  const next = h('button', { type: 'button', text: 'Next →', onclick: () => { offset += PAGE; refresh(); } });
  const empty = h('p.empty', { hidden: true, text: 'No runs match.' });

  root.append(h('section.page.runs',
    h('div.page-head', h('h1', 'Runs'), filters),
    h('div.table-wrap', table), empty,
    h('div.pager', prev, summary, next)));

  async function refresh() {
    clearTimeout(timer);
    try {
      const list = await get(`/runs${qs({ status: status.value, kind: kind.value, limit: PAGE, offset })}`);
      if (!alive) return;
      render(list);
      ctx.clearError();
    } catch (e) {
      if (alive) ctx.showError(`Runs: ${e.message}`);
    }
    if (alive) timer = setTimeout(refresh, 3000);
  }

  // Rows are kept by run id and updated in place (KeyedRows).
  const rows = new KeyedRows(tbody, makeRow, updateRow);
  function render(list) {
    const items = list.items || [];
    rows.render(items);
    const total = list.total ?? items.length;
    summary.textContent = total ? `${offset + 1}–${offset + items.length} of ${total}` : '';
    prev.disabled = offset === 0;
    next.disabled = offset + items.length >= total;
    empty.hidden = items.length > 0;
  }

  function makeRow(r) {
    const row = {
      link: h('a.run-link', { href: `#/runs/${encodeURIComponent(r.id)}` }),
      kind: h('td.kind'), twin: h('td.twin'), status: h('td.status'),
      simulated: h('td.simulated'), started: h('td.started'),
    };
    row.tr = h('tr', { dataset: { runId: r.id } },
      h('td.run', row.link), row.kind, row.twin, row.status, row.simulated, row.started);
    return row;
  }

  function updateRow(row, r) {
    row.link.textContent = runLabel(r);
    row.kind.textContent = r.kind;
    // A deleted twin's runs still name it, without a link: a twin created
    // since under the id is another twin.
    const twinKey = `${r.twin_id}/${r.twin_deleted}`;
    if (row.twinKey !== twinKey || !row.twin.firstChild) {
      row.twinKey = twinKey;
      clear(row.twin).append(r.twin_deleted
        ? (r.twin_id ? `${shortId(r.twin_id)} (deleted)` : 'deleted')
        : r.twin_id
          ? h('a', { href: `#/twins/${encodeURIComponent(r.twin_id)}`, text: shortId(r.twin_id) })
          : '—');
    }
    row.status.textContent = r.status;
    row.status.className = `status status-${r.status}`;
    row.simulated.textContent = `${fmt(r.simulated_s)} s`;
    row.started.textContent = fmtTime(r.created_at);
  }

  refresh();
  return () => { alive = false; clearTimeout(timer); };
}
