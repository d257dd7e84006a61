// The WebSocket to guffd (docs/viewer.md "The WebSocket protocol"; server/web_protocol.h): one
// binary message per envelope, a kind byte first. The token goes in the first message (HELLO),
// never in the URL: a URL's query lands in server and proxy logs and in the browser's history.

// The envelope kinds: client to server below 0x80, server to client above.
const Kind = Object.freeze({ HELLO: 0x01, CALL: 0x02, REPORT: 0x03, REPLY: 0x82, FRAME: 0x83, STREAM_END: 0x84 });

export const STATUS_NAMES = [
  'OK', 'CANCELLED', 'UNKNOWN', 'INVALID_ARGUMENT', 'DEADLINE_EXCEEDED', 'NOT_FOUND', 'ALREADY_EXISTS',
  'PERMISSION_DENIED', 'RESOURCE_EXHAUSTED', 'FAILED_PRECONDITION', 'ABORTED', 'OUT_OF_RANGE', 'UNIMPLEMENTED',
  'INTERNAL', 'UNAVAILABLE', 'DATA_LOSS', 'UNAUTHENTICATED',
];

// A refused call: the gRPC status code and message, as a gRPC client would get them.
export class CallError extends Error {
  constructor(method, code, message) {
    super(`${method}: ${STATUS_NAMES[code] ?? code}: ${message}`);
    this.method = method;
    this.code = code;
    this.status = STATUS_NAMES[code] ?? String(code);
    this.detail = message;
  }
}

const utf8 = new TextDecoder();
const utf8Encoder = new TextEncoder();

export class Connection {
  // handlers: onFrame(bytes: Uint8Array, size), onStreamEnd(code, message), onClose(code, reason)
  constructor(url, token, handlers) {
    this.url = url;
    this.token = token;
    this.handlers = handlers;
    this.nextId = 1;
    this.pending = new Map();
    this.bytesReceived = 0;
    this.ws = null;
  }

  open() {
    return new Promise((resolve, reject) => {
      const ws = new WebSocket(this.url);
      ws.binaryType = 'arraybuffer';
      this.ws = ws;
      let opened = false;
      ws.onopen = () => {
        opened = true;
        const token = utf8Encoder.encode(this.token);
        const hello = new Uint8Array(1 + token.length);
        hello[0] = Kind.HELLO;
        hello.set(token, 1);
        ws.send(hello);
        resolve();
      };
      ws.onmessage = (e) => this.receive(new Uint8Array(e.data));
      ws.onclose = (e) => {
        for (const [, p] of this.pending) p.reject(new CallError(p.method, 14, `the connection closed (${e.code})`));
        this.pending.clear();
        if (!opened) reject(new Error(`cannot open ${this.url} (WebSocket close ${e.code})`));
        this.handlers.onClose?.(e.code, e.reason);
      };
    });
  }

  close() {
    this.ws?.close(1000);
  }

  // A unary call of guff.v1.Guff: resolves with the reply's bytes, rejects with a CallError.
  call(method, request) {
    const id = this.nextId++;
    const name = utf8Encoder.encode(method);
    const msg = new Uint8Array(6 + name.length + request.length);
    msg[0] = Kind.CALL;
    new DataView(msg.buffer).setUint32(1, id, true);
    msg[5] = name.length;
    msg.set(name, 6);
    msg.set(request, 6 + name.length);
    return new Promise((resolve, reject) => {
      this.pending.set(id, { method, resolve, reject });
      this.ws.send(msg);
    });
  }

  // A ClientReport's bytes: the first opens the stream.
  report(bytes) {
    const msg = new Uint8Array(1 + bytes.length);
    msg[0] = Kind.REPORT;
    msg.set(bytes, 1);
    this.ws.send(msg);
  }

  receive(data) {
    this.bytesReceived += data.length;
    const view = new DataView(data.buffer, data.byteOffset, data.byteLength);
    switch (data[0]) {
      case Kind.FRAME:
        this.handlers.onFrame(data.subarray(1), data.length);
        return;
      case Kind.REPLY: {
        const id = view.getUint32(1, true);
        const code = view.getUint32(5, true);
        const n = view.getUint16(9, true);
        const message = utf8.decode(data.subarray(11, 11 + n));
        const p = this.pending.get(id);
        if (!p) return;
        this.pending.delete(id);
        if (code === 0) p.resolve(data.subarray(11 + n));
        else p.reject(new CallError(p.method, code, message));
        return;
      }
      case Kind.STREAM_END:
        this.handlers.onStreamEnd?.(view.getUint32(1, true), utf8.decode(data.subarray(5)));
        return;
      default:
        console.warn(`guff: unknown message kind ${data[0]}`);
    }
  }
}
