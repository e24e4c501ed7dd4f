// The studio's WebSocket: JSON control messages both ways, binary scene packets from the server
// (charli/studio/protocol.py has the layout: u32 header length, JSON header, padding, typed sections).

export function decodePacket(buffer) {
  const view = new DataView(buffer);
  const n = view.getUint32(0, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 4, n)));
  let offset = 4 + n + ((4 - ((4 + n) % 4)) % 4);
  const sections = {};
  for (const [name, dtype, count] of header.sections) {
    sections[name] = dtype === "f32" ? new Float32Array(buffer, offset, count) : new Uint32Array(buffer, offset, count);
    offset += 4 * count;
  }
  return { header, sections };
}

export class Channel {
  // handlers: {json(msg, length), packet({header, sections}, bytes), open(), close(reason)}; the token is
  // in a cookie the page's first load set (or, for a page opened so, in its URL)
  constructor(handlers) {
    this.handlers = handlers;
    const params = new URLSearchParams(location.search);
    const token = params.get("token");
    const scheme = location.protocol === "https:" ? "wss:" : "ws:";
    this.url = `${scheme}//${location.host}/ws` + (token ? `?token=${encodeURIComponent(token)}` : "");
    this.bytesReceived = 0;
    this.connect();
  }

  connect() {
    const ws = new WebSocket(this.url);
    ws.binaryType = "arraybuffer";
    ws.onopen = () => this.handlers.open();
    ws.onclose = (ev) => this.handlers.close(ev.reason || "the studio's server stopped");
    ws.onmessage = (ev) => {
      if (typeof ev.data === "string") {
        this.handlers.json(JSON.parse(ev.data), ev.data.length);
      } else {
        this.bytesReceived += ev.data.byteLength;
        this.handlers.packet(decodePacket(ev.data), ev.data.byteLength);
      }
    };
    this.ws = ws;
  }

  send(msg) {
    if (this.ws.readyState === WebSocket.OPEN) this.ws.send(JSON.stringify(msg));
  }
}
