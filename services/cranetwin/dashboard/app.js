// The dashboard: hash routing between the pages, the error box and the
// API token. Everything goes through the public REST and SSE API.
import { getToken, setToken } from './api.js';
import { fleetPage } from './fleet.js';
import { twinPage } from './twin.js';
import { runPage } from './run.js';
import { runsPage } from './runs.js';
import { comparePage } from './compare.js';
import { createPage } from './create.js';
import { h } from './util.js';

const root = document.getElementById('app');
const errorBox = document.getElementById('error');
let leave = null;

const ctx = {
  showError(msg) {
    errorBox.textContent = msg;
    errorBox.hidden = false;
  },
  clearError() {
    errorBox.textContent = '';
    errorBox.hidden = true;
  },
  go(hash) { location.hash = hash; },
};

function parse(hash) {
  const raw = (hash || '').replace(/^#/, '') || '/';
  const [path, query = ''] = raw.split('?');
  const params = new URLSearchParams(query);
  const parts = path.split('/').filter(Boolean).map(decodeURIComponent);
  return { parts, params };
}

function route() {
  if (leave) { try { leave(); } catch (e) { console.error(e); } leave = null; }
  root.replaceChildren();
  ctx.clearError();
  const { parts, params } = parse(location.hash);
  let page;
  let nav = null;
  if (parts.length === 0) { page = () => fleetPage(root, ctx); nav = 'nav-fleet'; }
  else if (parts[0] === 'twins' && parts[1]) page = () => twinPage(root, ctx, parts[1]);
  else if (parts[0] === 'runs' && parts[1]) page = () => runPage(root, ctx, parts[1]);
  else if (parts[0] === 'runs') { page = () => runsPage(root, ctx, params); nav = 'nav-runs'; }
  else if (parts[0] === 'compare') page = () => comparePage(root, ctx, (params.get('runs') || '').split(',').map((x) => x.trim()).filter(Boolean), params.get('channels'));
  else if (parts[0] === 'create') { page = () => createPage(root, ctx); nav = 'nav-create'; }
  else page = () => { root.append(h('section.page', h('h1', 'Not found'), h('p', h('a', { href: '#/', text: 'Back to the fleet' })))); };
  for (const id of ['nav-fleet', 'nav-runs', 'nav-create']) {
    const a = document.getElementById(id);
    if (id === nav) a.setAttribute('aria-current', 'page'); else a.removeAttribute('aria-current');
  }
  try {
    leave = page() || null;
  } catch (e) {
    console.error(e);
    ctx.showError(String(e.message || e));
  }
}

// API token: kept for this tab only (sessionStorage).
const tokenInput = document.getElementById('api-token');
const tokenForm = document.getElementById('token-form');
tokenInput.value = getToken();
tokenForm.addEventListener('submit', (e) => {
  e.preventDefault();
  setToken(tokenInput.value.trim());
  tokenForm.classList.toggle('has-token', !!getToken());
});
tokenInput.addEventListener('change', () => setToken(tokenInput.value.trim()));
tokenForm.classList.toggle('has-token', !!getToken());

window.addEventListener('hashchange', route);
route();
