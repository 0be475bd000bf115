// Client of the stmc serve HTTP API (docs/api.md). Every call resolves to
// {ok, status, data, text} and never throws: a network failure is status 0 with data.error set.

async function request(method, path, body, {contentType = 'application/json', raw = false} = {}) {
  const init = {method, headers: {}};
  if (body !== undefined) {
    init.headers['Content-Type'] = contentType;
    init.body = typeof body === 'string' ? body : JSON.stringify(body);
  }
  let res;
  try {
    res = await fetch(path, init);
  } catch (e) {
    return {ok: false, status: 0, data: {error: `the server is unreachable (${e.message})`}};
  }
  const text = await res.text();
  let data = null;
  const type = res.headers.get('Content-Type') || '';
  if (!raw || !res.ok) {
    if (type.includes('json') || text.startsWith('{')) {
      try {
        data = JSON.parse(text);
      } catch (e) {
        data = {error: `bad JSON from the server: ${e.message}`};
      }
    }
  }
  if (!res.ok && !(data && data.error)) data = {error: `HTTP ${res.status}: ${text.slice(0, 200)}`};
  return {ok: res.ok, status: res.status, data, text};
}

export const api = {
  health: () => request('GET', '/api/health'),
  plan: (timeline, overlap, mode) => {
    const body = {timeline};
    if (overlap !== undefined && overlap !== null) body.overlap = overlap;
    if (mode) body.mode = mode;
    return request('POST', '/api/plan', body);
  },
  parseText: (text) => request('POST', '/api/timeline/parse', text, {contentType: 'text/plain'}),
  formatText: (timeline) => request('POST', '/api/timeline/format', timeline, {raw: true}),
  submit: (timeline, options) => request('POST', '/api/jobs', {timeline, options}),
  job: (id) => request('GET', `/api/jobs/${encodeURIComponent(id)}`),
  cancel: (id) => request('POST', `/api/jobs/${encodeURIComponent(id)}/cancel`),
  // POST a motion JSON (as GET .../result?format=json answers it), get that file back: a take
  // whose job the server no longer has (restarted; it keeps the last 32 jobs).
  exportUrl: (format) => `/api/export?format=${format}`,
  resultUrl: (id, format) => `/api/jobs/${encodeURIComponent(id)}/result?format=${format}`,
  result: (id, format) => request('GET', `/api/jobs/${encodeURIComponent(id)}/result?format=${format}`),
};

// The messages of an error response: [{message, track?, interval?, field?, line?}].
export function errorList(data) {
  if (!data) return [{message: 'unknown error'}];
  if (Array.isArray(data.errors) && data.errors.length > 0) return data.errors;
  return [{message: data.error || 'unknown error'}];
}
