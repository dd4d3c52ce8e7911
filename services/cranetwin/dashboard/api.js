// The REST client: JSON in and out, problem+json errors as ApiError, the
// bearer token (sessionStorage) on mutating requests.

const BASE = '/api/v1';
const TOKEN_KEY = 'cranetwin.token';

export function getToken() {
  try { return sessionStorage.getItem(TOKEN_KEY) || ''; } catch { return ''; }
}

export function setToken(t) {
  try {
    if (t) sessionStorage.setItem(TOKEN_KEY, t); else sessionStorage.removeItem(TOKEN_KEY);
  } catch { /* storage disabled */ }
}

export class ApiError extends Error {
  constructor(status, problem) {
    super(problem && (problem.detail || problem.title) || `HTTP ${status}`);
    this.status = status;
    this.problem = problem || {};
    this.field = this.problem.field || null;
  }
}

export async function request(method, path, body, { signal } = {}) {
  const headers = { accept: 'application/json, application/problem+json' };
  const init = { method, headers, signal };
  if (body !== undefined) {
    headers['content-type'] = 'application/json';
    init.body = JSON.stringify(body);
  }
  if (method !== 'GET' && method !== 'HEAD') {
    const t = getToken();
    if (t) headers.authorization = `Bearer ${t}`;
  }
  const res = await fetch(path.startsWith('/') && !path.startsWith(BASE) ? BASE + path : path, init);
  const text = await res.text();
  let data = null;
  if (text) {
    try { data = JSON.parse(text); } catch { data = { detail: text }; }
  }
  if (!res.ok) throw new ApiError(res.status, data);
  return data;
}

export const get = (p, o) => request('GET', p, undefined, o);
export const post = (p, b, o) => request('POST', p, b === undefined ? {} : b, o);
export const patch = (p, b, o) => request('PATCH', p, b, o);
export const del = (p, o) => request('DELETE', p, undefined, o);

export function qs(params) {
  const u = new URLSearchParams();
  for (const [k, v] of Object.entries(params)) {
    if (v !== undefined && v !== null && v !== '') u.set(k, String(v));
  }
  const s = u.toString();
  return s ? `?${s}` : '';
}

export const liveUrl = (id) => `${BASE}/twins/${encodeURIComponent(id)}/live`;
export const csvUrl = (id) => `${BASE}/runs/${encodeURIComponent(id)}/trajectory?format=csv`;

// The models' descriptions, fetched once.
const modelCache = new Map();
export async function model(kind) {
  if (!modelCache.has(kind)) {
    const p = get(`/models/${encodeURIComponent(kind)}`);
    modelCache.set(kind, p);
    p.catch(() => modelCache.delete(kind));
  }
  return modelCache.get(kind);
}

let modelsPromise = null;
export async function models() {
  if (!modelsPromise) {
    modelsPromise = get('/models').then((d) => {
      const list = Array.isArray(d) ? d : (d && d.items) || [];
      return list.map((m) => (typeof m === 'string' ? { kind: m } : m));
    });
    modelsPromise.catch(() => { modelsPromise = null; });
  }
  return modelsPromise;
}
