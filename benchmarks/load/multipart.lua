-- wrk script: POST one prepared multipart body (a file named by the first argument, its
-- Content-Type by the second), count non-2xx answers, and print the figures as one JSON line.
local body_file, content_type = nil, nil
local request_bytes = nil

function init(args)
  body_file, content_type = args[1], args[2]
  local f = assert(io.open(body_file, "rb"))
  local body = f:read("*a")
  f:close()
  request_bytes = wrk.format("POST", wrk.path, {["Content-Type"] = content_type}, body)
end

function request()
  return request_bytes
end

function done(summary, latency, requests)
  local e = summary.errors
  io.write(string.format(
    '{"requests": %d, "duration_us": %d, "bytes": %d, "p50_us": %d, "p90_us": %d, "p95_us": %d, "p99_us": %d, ' ..
    '"max_us": %d, "mean_us": %.1f, "connect_errors": %d, "read_errors": %d, "write_errors": %d, ' ..
    '"status_errors": %d, "timeouts": %d}\n',
    summary.requests, summary.duration, summary.bytes, latency:percentile(50), latency:percentile(90),
    latency:percentile(95), latency:percentile(99), latency.max, latency.mean, e.connect, e.read, e.write,
    e.status, e.timeout))
end
