// Runs an ONNX model in ONNX Runtime (the pinned onnxruntime-node, CPU) for the export checks and
// `bench export`: node run_onnx.mjs request.json. Tensors travel as raw little-endian float32
// files; the request and the result are JSON (format in src/export/onnx_runtime.h).
import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { performance } from 'node:perf_hooks';
import * as ort from 'onnxruntime-node';

function readTensor(spec) {
  const bytes = readFileSync(spec.file);
  const count = spec.shape.reduce((a, b) => a * b, 1);
  if (bytes.length !== count * 4) {
    throw new Error(`${spec.file}: expected ${count * 4} bytes for shape [${spec.shape}], found ${bytes.length}`);
  }
  // A copy: the Buffer's offset in Node's pool need not be 4-byte aligned.
  const data = new Float32Array(bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.length));
  return new ort.Tensor('float32', data, spec.shape);
}

function frameOf(tensor, t) {
  const [, ...rest] = tensor.dims;
  const size = rest.reduce((a, b) => a * b, 1);
  return new ort.Tensor('float32', tensor.data.slice(t * size, (t + 1) * size), [1, ...rest]);
}

async function main() {
  const request = JSON.parse(readFileSync(process.argv[2], 'utf8'));
  const session = await ort.InferenceSession.create(request.model, {
    intraOpNumThreads: request.threads ?? 1,
    interOpNumThreads: 1,
    executionMode: 'sequential',
    graphOptimizationLevel: 'all',
  });
  const inputs = {};
  for (const [name, spec] of Object.entries(request.inputs)) inputs[name] = readTensor(spec);
  const calls = request.calls ?? 1;
  const warmup = request.warmup ?? 0;
  const ms = [];
  const cpuMs = [];  // process CPU time (user + system) per call: robust to other processes' load
  let outputs = {};
  const timed = async (feeds) => {
    const cpu = process.cpuUsage();
    const start = performance.now();
    const out = await session.run(feeds);
    ms.push(performance.now() - start);
    const used = process.cpuUsage(cpu);
    cpuMs.push((used.user + used.system) / 1000);
    return out;
  };

  if (request.loop) {
    // Step model: frame t of the sequence input, state inputs fed from the previous call's
    // '<name>_next' outputs; frame outputs concatenated along axis 0.
    const sequence = inputs[request.loop.sequence_input];
    const frames = sequence.dims[0];
    const initial = { ...inputs };
    delete initial[request.loop.sequence_input];
    const runSequence = async (timedCall) => {
      let state = { ...initial };
      const collected = {};
      for (let t = 0; t < frames; ++t) {
        const feeds = { ...state, [request.loop.sequence_input]: frameOf(sequence, t) };
        const out = timedCall ? await timed(feeds) : await session.run(feeds);
        const next = {};
        for (const [name, value] of Object.entries(out)) {
          if (name.endsWith('_next')) next[name.slice(0, -5)] = value;
          else (collected[name] ??= []).push(value);
        }
        state = { ...state, ...next };
      }
      const stacked = {};
      for (const [name, list] of Object.entries(collected)) {
        const [, ...rest] = list[0].dims;
        const data = new Float32Array(list.reduce((n, v) => n + v.data.length, 0));
        let offset = 0;
        for (const v of list) { data.set(v.data, offset); offset += v.data.length; }
        stacked[name] = { data, dims: [list.length * list[0].dims[0], ...rest] };
      }
      return stacked;
    };
    for (let w = 0; w < warmup; ++w) await runSequence(false);
    for (let c = 0; c < calls; ++c) outputs = await runSequence(true);
  } else {
    for (let w = 0; w < warmup; ++w) await session.run(inputs);
    for (let c = 0; c < calls; ++c) outputs = await timed(inputs);
  }

  const result = { outputs: {}, ms, cpu_ms: cpuMs };
  for (const [name, value] of Object.entries(outputs)) {
    const file = join(request.output_dir, `${name}.bin`);
    const data = value.data instanceof Float32Array ? value.data : Float32Array.from(value.data);
    writeFileSync(file, Buffer.from(data.buffer, data.byteOffset, data.byteLength));
    result.outputs[name] = { shape: Array.from(value.dims), file };
  }
  writeFileSync(join(request.output_dir, 'result.json'), JSON.stringify(result));
}

main().catch((error) => {
  process.stderr.write(`${error.message ?? error}\n`);
  process.exit(1);
});
