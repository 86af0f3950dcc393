// JSON calls to the labeler API. Every state-changing call sends application/json.

export class ApiError extends Error {
  constructor(status, detail, data) {
    super(`${status}: ${detail}`);
    this.status = status;
    this.detail = detail;
    this.data = data;
  }
}

export class ConflictError extends ApiError {
  constructor(detail, current) {
    super(409, detail, { current });
    this.current = current;
  }
}

export async function api(method, path, body) {
  const options = { method, headers: {}, credentials: "same-origin", cache: "no-store" };
  if (body !== undefined) {
    options.headers["Content-Type"] = "application/json";
    options.body = JSON.stringify(body);
  }
  const response = await fetch(path, options);
  const data = await response.json().catch(() => ({}));
  if (response.status === 409) throw new ConflictError(data.detail, data.current);
  if (!response.ok) {
    const detail = typeof data.detail === "string" ? data.detail : JSON.stringify(data.detail);
    throw new ApiError(response.status, detail || response.statusText, data);
  }
  return data;
}

export function recordingUrl(name) {
  return `/api/recordings/${name.split("/").map(encodeURIComponent).join("/")}`;
}

export function frameUrl(name, index, fileVersion) {
  return `${recordingUrl(name)}/frames/${index}.jpg?v=${encodeURIComponent(fileVersion)}`;
}
