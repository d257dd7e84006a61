// The HUD: what the stream does (received frame rate counted on the server's clock, bytes per
// second, latency, drops, the rate served; a budgeted stream's budget as the server counts it)
// and what drawing costs (the page's frame time).
const WINDOW = 32; // frames the received rate and the latency are measured over

export class Hud {
  constructor(element, context) {
    this.element = element;
    this.context = context;
    this.times = new Float64Array(WINDOW); // server_time of the last frames
    this.latencies = new Float64Array(WINDOW);
    this.count = 0;
    this.bytes = []; // [wall ms, bytes] of the last second
    this.byteSum = 0;
    this.last = null;
    this.decodeMs = 0;
    this.renderMs = 0;
    this.frameInterval = 0;
    this.lastRender = 0;
    this.lastDraw = 0;
  }

  frame(f, size, decodeMs) {
    const k = this.count++ % WINDOW;
    this.times[k] = f.serverTime;
    this.latencies[k] = Date.now() - f.sampledUnixNs / 1e6;
    const now = performance.now();
    this.bytes.push([now, size]);
    this.byteSum += size;
    while (this.bytes.length && this.bytes[0][0] < now - 1000) this.byteSum -= this.bytes.shift()[1];
    this.decodeMs = 0.9 * this.decodeMs + 0.1 * decodeMs;
    this.last = {
      tick: f.tick, drops: f.drops, fps: f.fps, serverTime: f.serverTime, maxKbps: f.maxKbps ?? 0,
      budgetKbps: f.budgetKbps ?? 0, deferred: f.deferredCount ?? 0,
    };
  }

  rendered(now, ms) {
    if (this.lastRender) this.frameInterval = 0.95 * this.frameInterval + 0.05 * (now - this.lastRender);
    this.lastRender = now;
    this.renderMs = 0.95 * this.renderMs + 0.05 * ms;
    if (now - this.lastDraw > 250) {
      this.lastDraw = now;
      this.draw();
    }
  }

  // Frames per second of server time over the last WINDOW frames (frames received / the world
  // time they span), so it says what the stream delivers whatever the page's own clock does.
  receivedRate() {
    const n = Math.min(this.count, WINDOW);
    if (n < 2) return 0;
    const newest = this.times[(this.count - 1) % WINDOW];
    const oldest = this.times[(this.count - n) % WINDOW];
    return newest > oldest ? (n - 1) / (newest - oldest) : 0;
  }

  snapshot() {
    const n = Math.min(this.count, WINDOW);
    let latency = 0;
    for (let i = 0; i < n; ++i) latency += this.latencies[i] / n;
    return {
      frames: this.count,
      receivedFps: this.receivedRate(),
      kibPerSecond: this.byteSum / 1024,
      bytesPerSecond: this.byteSum,
      latencyMs: latency,
      drops: this.last?.drops ?? 0,
      servedFps: this.last?.fps ?? 0,
      tick: this.last?.tick ?? 0,
      serverTime: this.last?.serverTime ?? 0,
      decodeMs: this.decodeMs,
      renderMs: this.renderMs,
      frameIntervalMs: this.frameInterval,
      // The server's figures (Frame.max_kbps, budget_kbps, the last frame's deferred characters):
      // budget_kbps counts framing the page never sees, so it is not bandwidth above.
      maxKbps: this.last?.maxKbps ?? 0,
      budgetKbps: this.last?.budgetKbps ?? 0,
      deferred: this.last?.deferred ?? 0,
    };
  }

  draw() {
    const s = this.snapshot();
    const c = this.context();
    const tick = c.info ? `${c.info.tickRateHz} Hz` : '?';
    this.element.innerHTML = '';
    const rows = [
      ['received', `${s.receivedFps.toFixed(1)} fps (served ${s.servedFps} fps, tick ${tick})`],
      ['bandwidth', `${s.kibPerSecond.toFixed(1)} KiB/s`],
      ...(s.maxKbps > 0 ? [['budget', `${s.maxKbps} kbit/s (${s.budgetKbps.toFixed(0)} used, ${s.deferred} deferred)`]] : []),
      ['latency', `${s.latencyMs.toFixed(1)} ms`],
      ['drops', String(s.drops)],
      ['characters', String(c.characters)],
      ['page', `${s.renderMs.toFixed(2)} ms draw + ${s.decodeMs.toFixed(2)} ms decode per frame, every ${s.frameIntervalMs.toFixed(1)} ms`],
      ['geometry', c.types.some((t) => t.assets) ? 'GetTypeAssets (GPU skinning)' : 'none from guffd: skeletons / points'],
    ];
    for (const [k, v] of rows) {
      const line = document.createElement('div');
      const b = document.createElement('b');
      b.textContent = `${k} `;
      line.append(b, v);
      this.element.append(line);
    }
  }
}
