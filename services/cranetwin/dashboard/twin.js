// #/twins/{id} — one twin live: schematic, rolling plots, transfer,
// cancel, controller editor, its runs.
import { get, post, patch, del, model as getModel, liveUrl, qs } from './api.js';
import { h, clear, fmt, fmtRad, deg, swayMag, seaSummary, shortId, fmtTime, KeyedRows } from './util.js';
import { Plot, RingTable } from './plot.js';
import { Schematic } from './schematic.js';

const WINDOW_S = 30;

export function twinPage(root, ctx, id) {
  let alive = true;
  let es = null;
  let poll = 0;
  let twin = null;
  let desc = null;
  let schematic = null;
  let lastRunId = null;
  let lastT = -Infinity;
  let twinSeq = 0; // the newest twin request: older answers are dropped
  let runsSeq = 0; // the same for the runs list
  let runDuration = { id: null, s: 0 }; // the current run's planned length
  const plots = [];
  const enc = encodeURIComponent(id);

  // --- skeleton -----------------------------------------------------------
  const title = h('h1#twin-name', { text: '…' });
  const stateEl = h('span#twin-state.big-state', { text: '' });
  const meta = h('dl.meta');
  const faultBox = h('p.fault-reason', { hidden: true });
  const swayNow = h('span.big-number', { text: '—' });
  const swayRad = h('span.sub', { text: '' });
  const tNow = h('span.big-number.small', { text: '—' });
  const progress = h('progress', { max: 1, value: 0, 'aria-label': 'run progress' });
  const runLinks = h('div.run-links');
  const cancel = h('button#cancel-run.danger', { type: 'button', disabled: true, text: 'Cancel run', onclick: onCancel });
  const remove = h('button#delete-twin.danger', { type: 'button', disabled: true, text: 'Delete twin', onclick: onDelete });
  const readouts = h('div.readouts',
    h('div.readout', h('span.label', 'State'), stateEl),
    h('div.readout', h('span.label', 'Sway (ground)'), swayNow, swayRad),
    h('div.readout', h('span.label', 'Run time'), tNow, progress),
    h('div.readout.actions', runLinks, cancel, remove));

  const svg = document.createElementNS('http://www.w3.org/2000/svg', 'svg');
  svg.id = 'schematic';
  const plotEls = {
    positions: h('div#plot-positions'),
    sway: h('div#plot-sway'),
    control: h('div#plot-control'),
    sliding: h('div#plot-sliding'),
  };

  // transfer form
  const targets = h('div.targets');
  const plannerKind = h('select', { name: 'planner.kind', id: 'planner-kind' },
    h('option', { value: 'smooth_step', text: 'smooth step' }),
    h('option', { value: 'jerk_limited', text: 'jerk limited' }));
  const duration = h('input', { name: 'planner.duration_s', id: 'planner-duration', type: 'number', step: 'any', min: '0', value: '8' });
  const jerkFields = h('div.jerk-fields', { hidden: true },
    field('Max velocity', h('input', { name: 'planner.max_velocity', type: 'number', step: 'any', value: '1' }), 'per s'),
    field('Max acceleration', h('input', { name: 'planner.max_acceleration', type: 'number', step: 'any', value: '0.5' }), 'per s²'),
    field('Max jerk', h('input', { name: 'planner.max_jerk', type: 'number', step: 'any', value: '1' }), 'per s³'),
    h('label.check', h('input', { name: 'planner.zv_shaping', type: 'checkbox' }), ' ZV shaping'));
  const durationField = field('Duration', duration, 's');
  const pace = h('select', { name: 'pace', id: 'pace' },
    h('option', { value: 'realtime', text: 'realtime' }), h('option', { value: 'fast', text: 'fast' }));
  const settle = h('input', { name: 'settle_s', type: 'number', step: 'any', min: '0', placeholder: 'twin default' });
  const startBtn = h('button#start-transfer.primary', { type: 'submit', text: 'Start transfer' });
  const transferMsg = h('p#transfer-msg.form-msg', { role: 'status' });
  const transferForm = h('form#transfer-form.card', { onsubmit: onTransfer },
    h('h2', 'Transfer'), targets,
    h('div.row', field('Planner', plannerKind), durationField, field('Pace', pace), field('Settle', settle, 's')),
    jerkFields, h('div.row', startBtn), transferMsg);
  plannerKind.addEventListener('change', () => {
    const jl = plannerKind.value === 'jerk_limited';
    jerkFields.hidden = !jl;
    durationField.hidden = jl;
  });

  // controller editor
  const ctrlText = h('textarea#controller-json', { name: 'controller', rows: 10, spellcheck: 'false', 'aria-label': 'controller JSON' });
  const saveCtrl = h('button#save-controller', { type: 'submit', text: 'Save controller' });
  const ctrlMsg = h('p#controller-msg.form-msg', { role: 'status' });
  const ctrlForm = h('form.card.controller-form', { onsubmit: onSaveController },
    h('h2', 'Controller'), h('p.muted', 'spec.controller as JSON; saved with PATCH while the twin is not running.'),
    ctrlText, h('div.row', saveCtrl), ctrlMsg);
  ctrlText.addEventListener('keydown', (e) => {
    if (e.key === 'Enter' && (e.ctrlKey || e.metaKey)) { e.preventDefault(); ctrlForm.requestSubmit(); }
  });

  const runsBody = h('tbody');
  // Kept by run id (KeyedRows): ticked boxes survive a refresh.
  const runRows = new KeyedRows(runsBody, makeRunRow, updateRunRow);
  const noRuns = h('tr.no-runs', h('td', { colspan: 6, class: 'muted', text: 'No runs yet.' }));
  const runsCard = h('section.card.runs-card', { id: 'twin-runs' },
    h('h2', 'Runs'),
    h('div.table-wrap', h('table.data.runs-table', h('thead', h('tr',
      h('th', 'Run'), h('th', 'Status'), h('th', 'Pace'), h('th', 'Simulated'), h('th', 'Started'), h('th', 'Compare'))), runsBody)),
    h('div.row', h('button', { type: 'button', text: 'Compare selected', onclick: compareSelected })));

  root.append(h('section.page.twin',
    h('div.page-head', h('div', title, meta, faultBox), h('a.runs-link', { href: '#twin-runs', text: 'Runs of this twin ↓', onclick: (e) => { e.preventDefault(); runsCard.scrollIntoView(); } })),
    readouts,
    h('div.twin-grid',
      h('section.card.schematic-card', h('h2', 'Schematic'), svg),
      h('section.plots', plotEls.positions, plotEls.sway, plotEls.control, plotEls.sliding)),
    h('div.twin-forms', transferForm, ctrlForm),
    runsCard));

  // --- live data ----------------------------------------------------------
  let ring = new RingTable(1200, 32);
  function makePlots(hz) {
    ring = new RingTable(Math.min(6000, Math.ceil(WINDOW_S * Math.max(hz || 20, 1) * 1.2) + 10), 32);
    const mk = (el, title, yLabel) => { const p = new Plot(el, { title, yLabel, window_s: WINDOW_S, height: 190 }); plots.push(p); return p; };
    plots.q = mk(plotEls.positions, 'Positions q', 'm, rad');
    plots.sw = mk(plotEls.sway, 'Sway, ground frame', 'rad');
    plots.u = mk(plotEls.control, 'Control effort u', 'N, N·m');
    plots.s = mk(plotEls.sliding, 'Sliding variables / signals', '');
    plots.known = '';
  }

  function onState(m) {
    if (!Number.isFinite(m.t_s)) return;
    if (m.t_s < lastT - 1e-9 || (m.run_id && m.run_id !== ring.runId)) { ring.clear(); ring.runId = m.run_id; }
    lastT = m.t_s;
    const row = {};
    for (const [k, v] of Object.entries(m.q || {})) row[`q.${k}`] = v;
    for (const [k, v] of Object.entries(m.u || {})) row[`u.${k}`] = v;
    for (const [k, v] of Object.entries(m.signals || {})) row[`s.${k}`] = v;
    const sw = m.sway_ground_rad || [];
    row['sw.d1'] = sw[0]; row['sw.d2'] = sw[1];
    ring.push(m.t_s, row);
    const names = ring.names.join('|');
    if (names !== plots.known) {
      plots.known = names;
      const unitOf = (c) => { const co = desc && desc.coordinates.find((x) => x.name === c); return co ? ` (${co.unit})` : ''; };
      const actUnit = (a) => { const ac = desc && desc.actuators.find((x) => x.name === a); return ac ? ` (${ac.unit})` : ''; };
      plots.q.setSeries(ring.names.filter((n) => n.startsWith('q.')).map((n) => ring.series(n, n.slice(2) + unitOf(n.slice(2)))));
      plots.sw.setSeries([ring.series('sw.d1', 'δ1 (rad)'), ring.series('sw.d2', 'δ2 (rad)')]);
      plots.u.setSeries(ring.names.filter((n) => n.startsWith('u.')).map((n) => ring.series(n, n.slice(2) + actUnit(n.slice(2)))));
      plots.s.setSeries(ring.names.filter((n) => n.startsWith('s.')).map((n) => ring.series(n, n.slice(2))));
    }
    for (const p of plots) p.invalidate();
    if (schematic) schematic.update(m);
    readoutsLater(m);
  }

  let pendingReadout = null;
  function readoutsLater(m) {
    const first = !pendingReadout;
    pendingReadout = m;
    if (!first) return;
    requestAnimationFrame(() => {
      const x = pendingReadout; pendingReadout = null;
      if (!x) return;
      const v = swayMag(x.sway_ground_rad);
      swayNow.textContent = v === null ? '—' : `${fmt(deg(v), 3)}°`;
      swayRad.textContent = v === null ? '' : `${fmt(v, 3)} rad`;
      tNow.textContent = `${fmt(x.t_s, 4)} s`;
      if (twin && twin.current_run && runDuration.id === twin.current_run && runDuration.s > 0) progress.value = Math.min(1, x.t_s / runDuration.s);
    });
  }

  function openStream() {
    if (es) return;
    es = new EventSource(liveUrl(id));
    es.addEventListener('state', (ev) => { try { onState(JSON.parse(ev.data)); } catch (e) { console.error(e); } });
    es.addEventListener('run', () => { if (alive) refreshTwin(); });
    es.onerror = () => { /* EventSource reconnects by itself */ };
  }

  // --- twin document ------------------------------------------------------
  // The twin and its runs, now and every 2 s (and on each SSE `run` event).
  async function refreshTwin() {
    clearTimeout(poll);
    const seq = ++twinSeq;
    try {
      const tw = await get(`/twins/${enc}`);
      if (!alive || seq !== twinSeq) return; // a newer refresh is under way
      const firstTime = !twin;
      twin = tw;
      if (firstTime) await setup();
      if (!alive) return;
      if (tw.current_run) lastRunId = tw.current_run;
      // At rest (no run streaming): draw where the crane stands, on a
      // still vessel, from the twin's own document.
      if (schematic && tw.state !== 'running' && tw.schematic_m) {
        schematic.update({ schematic_m: tw.schematic_m, vessel_pose: [0, 0, 0, 0, 0, 0], q: {} });
      }
      renderTwin();
      loadRuns();
    } catch (e) {
      if (seq !== twinSeq) return;
      if (alive) ctx.showError(e.status === 404 ? `No twin ${id}` : `Twin: ${e.message}`);
      if (e.status === 404) return;
    }
    if (alive) poll = setTimeout(refreshTwin, 2000);
  }

  async function setup() {
    try { desc = await getModel(twin.model.kind); } catch (e) { ctx.showError(`Model ${twin.model.kind}: ${e.message}`); }
    const params = { ...((desc && desc.thesis_model && desc.thesis_model.params) || {}), ...((twin.model && twin.model.params) || {}) };
    schematic = new Schematic(svg, { kind: twin.model.kind, params });
    makePlots(twin.telemetry_hz);
    // transfer targets: one per actuated coordinate, prefilled where it stands
    clear(targets);
    const coords = desc ? desc.coordinates : [];
    coords.forEach((c, i) => {
      if (!c.actuated) return;
      const cur = twin.current_q ? twin.current_q[i] : 0;
      targets.append(field(`Target ${c.name}`, h('input', { name: `target.${c.name}`, type: 'number', step: 'any', value: cur !== undefined ? String(+cur.toFixed(4)) : '', required: true }), c.unit, c.unit === 'rad' ? 'deg-hint' : null));
    });
    for (const inp of targets.querySelectorAll('input')) addDegHint(inp);
    if (twin.planning && twin.planning.planner) {
      const pl = twin.planning.planner;
      plannerKind.value = pl.kind;
      plannerKind.dispatchEvent(new Event('change'));
      if (pl.duration_s !== undefined) duration.value = pl.duration_s;
      for (const k of ['max_velocity', 'max_acceleration', 'max_jerk']) if (pl[k] !== undefined) transferForm.elements[`planner.${k}`].value = pl[k];
    }
    ctrlText.value = JSON.stringify(twin.controller, null, 2);
    openStream();
  }

  // How a live feed's samples without rates get them: the estimator the
  // twin named, or its format's default (the document's feed.rate_estimator).
  function estimatorRows(bank) {
    if (!bank || !bank.heave) return [];
    const one = (e) => (e.kind === 'savitzky_golay'
      ? `Savitzky-Golay order ${e.order}${e.span_s ? ` over ${e.span_s} s` : ` over ${e.window} samples`}`
      : e.kind === 'levant' ? `Levant, L ${e.lipschitz}` : e.kind);
    const kinds = ['heave', 'roll', 'pitch', 'yaw'].map((c) => one(bank[c] || {}));
    const text = kinds.every((k) => k === kinds[0]) ? kinds[0] : kinds.map((k, i) => `${['heave', 'roll', 'pitch', 'yaw'][i]} ${k}`).join('; ');
    return [h('dt', 'Rate estimator'), h('dd#rate-estimator', text)];
  }

  function renderTwin() {
    const tw = twin;
    title.textContent = tw.name || tw.id;
    document.title = `${tw.name} · cranetwin`;
    stateEl.textContent = tw.state;
    stateEl.className = `big-state state-${tw.state}`;
    const sea = seaSummary(tw.motion);
    clear(meta).append(
      h('dt', 'Vessel'), h('dd', tw.vessel),
      h('dt', 'Model'), h('dd', tw.model.kind),
      h('dt', 'Controller'), h('dd', (tw.controller && tw.controller.law && tw.controller.law.kind) || '—'),
      h('dt', 'Sea'), h('dd', `${sea.kind} ${sea.text}`),
      ...estimatorRows(tw.feed && tw.feed.rate_estimator),
      h('dt', 'Stands at'), h('dd', desc ? desc.coordinates.map((c, i) => `${c.name} ${c.unit === 'rad' ? fmtRad(tw.current_q[i]) : `${fmt(tw.current_q[i])} ${c.unit}`}`).join(', ') : (tw.current_q || []).map((v) => fmt(v)).join(', ')),
      h('dt', 'Id'), h('dd.mono', tw.id));
    faultBox.hidden = tw.state !== 'faulted';
    faultBox.textContent = tw.state === 'faulted' ? `Faulted: ${tw.fault_reason || 'unknown reason'}` : '';
    const running = tw.state === 'running';
    cancel.disabled = !running;
    remove.disabled = running;
    startBtn.disabled = running;
    saveCtrl.disabled = running;
    ctrlText.readOnly = running;
    clear(runLinks);
    if (running && tw.current_run) {
      runLinks.append(h('a#current-run', { href: `#/runs/${encodeURIComponent(tw.current_run)}`, text: `Current run ${shortId(tw.current_run)} →` }));
    } else if (lastRunId) {
      runLinks.append(h('a#last-run', { href: `#/runs/${encodeURIComponent(lastRunId)}`, text: `Last run ${shortId(lastRunId)} →` }));
    }
    if (!running) { progress.value = lastRunId ? progress.value : 0; }
  }

  // The twin's runs, newest first. The stored list may not have a run that
  // has just started yet (or still call it running for a moment after it
  // ended): the twin's current run, as GET /runs/{id} has it, goes on top.
  async function loadRuns() {
    const seq = ++runsSeq;
    const cur = twin && twin.state === 'running' ? twin.current_run : null;
    try {
      const [list, curDoc] = await Promise.all([
        get(`/twins/${enc}/runs${qs({ limit: 20 })}`),
        cur ? get(`/runs/${encodeURIComponent(cur)}`).catch(() => null) : null,
      ]);
      if (!alive || seq !== runsSeq) return;
      let items = list.items || [];
      if (curDoc) {
        runDuration = { id: curDoc.id, s: curDoc.duration_s };
        items = [curDoc, ...items.filter((r) => r.id !== curDoc.id)];
      }
      if (!lastRunId && items[0]) { lastRunId = items[0].id; renderTwin(); }
      renderRuns(items);
    } catch (e) { if (alive && seq === runsSeq) ctx.showError(`Runs: ${e.message}`); }
  }

  function makeRunRow(r) {
    const row = {
      status: h('span'), pace: h('td'), sim: h('td'), started: h('td'),
      box: h('input', { type: 'checkbox', class: 'cmp', value: r.id, 'aria-label': `compare run ${shortId(r.id)}` }),
    };
    row.tr = h('tr', { dataset: { runId: r.id } },
      h('td', h('a', { href: `#/runs/${encodeURIComponent(r.id)}`, text: shortId(r.id) })),
      h('td', row.status), row.pace, row.sim, row.started, h('td', row.box));
    return row;
  }

  function updateRunRow(row, r) {
    row.tr.dataset.status = r.status;
    row.status.className = `status status-${r.status}`;
    row.status.textContent = r.status;
    row.pace.textContent = r.pace;
    row.sim.textContent = `${fmt(r.simulated_s)} / ${fmt(r.duration_s)} s`;
    row.started.textContent = fmtTime(r.created_at);
  }

  function renderRuns(items) {
    runRows.render(items);
    if (items.length) noRuns.remove(); else if (!noRuns.parentNode) runsBody.append(noRuns);
  }

  function compareSelected() {
    const ids = [...runsBody.querySelectorAll('input.cmp:checked')].map((c) => c.value);
    if (ids.length < 2) { ctx.showError('Tick at least two runs to compare.'); return; }
    ctx.go(`#/compare?runs=${ids.join(',')}`);
  }

  // --- actions -------------------------------------------------------------
  async function onTransfer(e) {
    e.preventDefault();
    transferMsg.textContent = '';
    transferMsg.classList.remove('bad');
    const f = transferForm.elements;
    const target = {};
    for (const inp of targets.querySelectorAll('input[name^="target."]')) {
      if (inp.value.trim() === '') continue;
      target[inp.name.slice(7)] = Number(inp.value);
    }
    const planner = plannerKind.value === 'smooth_step'
      ? { kind: 'smooth_step', duration_s: Number(duration.value) }
      : { kind: 'jerk_limited', max_velocity: Number(f['planner.max_velocity'].value), max_acceleration: Number(f['planner.max_acceleration'].value), max_jerk: Number(f['planner.max_jerk'].value), zv_shaping: f['planner.zv_shaping'].checked };
    const body = { target, planner, pace: pace.value };
    if (settle.value.trim() !== '') body.settle_s = Number(settle.value);
    startBtn.disabled = true;
    try {
      const r = await post(`/twins/${enc}/transfers`, body);
      lastRunId = r.run_id;
      runDuration = { id: r.run_id, s: 0 };
      ring.clear();
      transferMsg.textContent = `Started run ${shortId(r.run_id)}.`;
      ctx.clearError();
      await refreshTwin();
    } catch (err) {
      transferMsg.textContent = problemText(err);
      transferMsg.classList.add('bad');
      startBtn.disabled = false;
    }
  }

  async function onCancel() {
    if (!twin || !twin.current_run) return;
    cancel.disabled = true;
    try {
      await post(`/runs/${encodeURIComponent(twin.current_run)}/cancel`);
      await refreshTwin();
    } catch (err) { ctx.showError(`Cancel: ${err.message}`); cancel.disabled = false; }
  }

  // The twin goes; its runs stay, listed without it (DELETE /twins/{id}).
  async function onDelete() {
    if (!twin || twin.state === 'running') return;
    if (!window.confirm(`Delete twin ${twin.name || shortId(id)}? Its runs are kept.`)) return;
    remove.disabled = true;
    try {
      await del(`/twins/${enc}`);
      ctx.go('#/');
    } catch (err) { ctx.showError(`Delete: ${err.message}`); remove.disabled = false; }
  }

  async function onSaveController(e) {
    e.preventDefault();
    ctrlMsg.textContent = '';
    ctrlMsg.classList.remove('bad');
    let controller;
    try { controller = JSON.parse(ctrlText.value); } catch (err) {
      ctrlMsg.textContent = `Not JSON: ${err.message}`; ctrlMsg.classList.add('bad'); ctrlText.setAttribute('aria-invalid', 'true'); return;
    }
    try {
      twin = await patch(`/twins/${enc}`, { controller });
      ctrlText.removeAttribute('aria-invalid');
      ctrlText.value = JSON.stringify(twin.controller, null, 2);
      ctrlMsg.textContent = 'Saved.';
      renderTwin();
    } catch (err) {
      ctrlText.setAttribute('aria-invalid', 'true');
      ctrlMsg.textContent = problemText(err);
      ctrlMsg.classList.add('bad');
    }
  }

  refreshTwin();
  return () => {
    alive = false;
    clearTimeout(poll);
    if (es) { es.close(); es = null; }
    for (const p of plots) p.destroy();
  };
}

// An API error for a form: its message, led by the field it names unless
// the message already starts with it.
function problemText(err) {
  const msg = err.message || String(err);
  return err.field && !msg.startsWith(err.field) ? `${err.field}: ${msg}` : msg;
}

export function field(label, input, unit, extraClass) {
  const id = input.id || `f-${(input.name || label).replace(/[^\w-]/g, '-')}-${Math.random().toString(36).slice(2, 6)}`;
  input.id = id;
  return h(`div.field${extraClass ? `.${extraClass}` : ''}`,
    h('label', { for: id, text: label }),
    h('div.input-unit', input, unit ? h('span.unit', { text: unit }) : null));
}

// A live "= x°" beside an input in radians.
export function addDegHint(inp) {
  const wrap = inp.parentElement;
  const unit = wrap && wrap.querySelector('.unit');
  if (!unit || unit.textContent !== 'rad') return;
  const hint = h('span.deg-hint');
  const upd = () => { const v = Number(inp.value); hint.textContent = inp.value.trim() !== '' && Number.isFinite(v) ? `= ${fmt(deg(v), 3)}°` : ''; };
  inp.addEventListener('input', upd);
  upd();
  wrap.append(hint);
}
