// Recordings: a ROS 2 bag in MCAP (rosbag2's default storage, `ros2 bag record`) opened in the
// page. Its topics of trajectory_msgs/msg/JointTrajectory, moveit_msgs/msg/DisplayTrajectory and
// sensor_msgs/msg/JointState are listed; the one picked is decoded (CDR, by its ros2msg schema)
// and turned into an energy request — a JointTrajectory or DisplayTrajectory message as
// {"type": "joint_trajectory", "message": …}, a JointState topic as {"type": "samples",
// "joint_states": […]} — which the server computes like any other (README.md: the API). No file
// leaves the page: only the request built from the messages.
//
// The libraries are loaded when the first recording is opened: @mcap/core (indexed reading of the
// file's chunks and summary), fzstd and lz4js (the chunk compressions rosbag2 writes, in plain
// JavaScript), @foxglove/rosmsg (the schema text) and @foxglove/rosmsg2-serialization (CDR).
import { fmt, escapeHtml } from './format.js';
import { requireCommonJs } from './commonjs.js';

const $ = (id) => document.getElementById(id);

// The message types the page analyses: schema name -> kind.
const KINDS = {
  'trajectory_msgs/msg/JointTrajectory': 'joint_trajectory',
  'moveit_msgs/msg/DisplayTrajectory': 'display_trajectory',
  'sensor_msgs/msg/JointState': 'joint_state',
};
const KIND_NAMES = { joint_trajectory: 'JointTrajectory', display_trajectory: 'DisplayTrajectory', joint_state: 'JointState' };

// "sensor_msgs/JointState" (as ROS 1 and some tools name it) -> "sensor_msgs/msg/JointState".
export function rosTypeName(name) {
  const parts = String(name ?? '').split('/');
  return parts.length === 2 ? `${parts[0]}/msg/${parts[1]}` : String(name ?? '');
}
export const kindOf = (schemaName) => KINDS[rosTypeName(schemaName)] ?? null;

// The chunk compressions decoded here (MCAP: "" is none).
export const COMPRESSIONS = ['', 'zstd', 'lz4'];

// The largest request body the page builds (the server's default limit is 2 MiB: --max-body)
// and the most JointState messages it sends (--max-samples, 100,000).
export const MAX_BODY_BYTES = 2 * 1024 * 1024 - 64 * 1024;
export const MAX_MESSAGES = 100000;

let libraries = null;
export function loadLibraries() {
  libraries ??= Promise.all([
    import('@mcap/core'),
    import('fzstd'),
    requireCommonJs('vendor/lz4js/lz4.js'),
    requireCommonJs('vendor/@foxglove/rosmsg/index.js'),
    requireCommonJs('vendor/@foxglove/rosmsg2-serialization/index.js', { packages: { '@foxglove/cdr': 'vendor/@foxglove/cdr/index.js' } }),
  ]).then(([mcap, fzstd, lz4, rosmsg, serialization]) => ({
    mcap,
    decompressHandlers: {
      zstd: (data, size) => fzstd.decompress(data, new Uint8Array(Number(size))),
      lz4: (data, size) => lz4.decompress(data, Number(size)),
    },
    parse: rosmsg.parse,
    MessageReader: serialization.MessageReader,
  }));
  libraries.catch(() => (libraries = null));
  return libraries;
}

const plain = (v) => (v == null ? [] : Array.from(v));
const timeOf = (t) => ({ sec: Number(t?.sec ?? 0), nanosec: Number(t?.nanosec ?? 0) });
const seconds = (t) => Number(t?.sec ?? 0) + Number(t?.nanosec ?? 0) * 1e-9;
const plural = (n, word) => `${n.toLocaleString('en-US')} ${word}${n === 1 ? '' : 's'}`;
const fromNanoseconds = (ns) => ({ sec: Number(ns / 1000000000n), nanosec: Number(ns % 1000000000n) });

// --- messages as the API takes them ----------------------------------------------------------

export function jointTrajectoryMessage(m) {
  return {
    joint_names: plain(m.joint_names),
    points: (m.points ?? []).map((p) => ({
      positions: plain(p.positions),
      velocities: plain(p.velocities),
      accelerations: plain(p.accelerations),
      effort: plain(p.effort),
      time_from_start: timeOf(p.time_from_start),
    })),
  };
}

export function displayTrajectoryMessage(m) {
  const state = m.trajectory_start?.joint_state ?? {};
  return {
    model_id: String(m.model_id ?? ''),
    trajectory: (m.trajectory ?? []).map((r) => ({ joint_trajectory: jointTrajectoryMessage(r.joint_trajectory ?? {}) })),
    trajectory_start: { joint_state: { name: plain(state.name), position: plain(state.position) } },
  };
}

// The joint trajectory a JointTrajectory or DisplayTrajectory message plays (its first).
export function trajectoryOf(kind, message) {
  return kind === 'display_trajectory' ? message.trajectory?.[0]?.joint_trajectory ?? { joint_names: [], points: [] } : message;
}

const samplesFor = (duration, lo, hi) => Math.max(lo, Math.min(hi, Math.round(duration * 100) + 1));

// A JointTrajectory or DisplayTrajectory message (decoded) as a request's trajectory.
export function trajectoryRequest(kind, decoded, { interpolation = 'controller' } = {}) {
  const message = kind === 'display_trajectory' ? displayTrajectoryMessage(decoded) : jointTrajectoryMessage(decoded);
  const points = trajectoryOf(kind, message).points;
  const duration = points.length ? seconds(points[points.length - 1].time_from_start) : 0;
  const trajectory = { type: 'joint_trajectory', message };
  if (interpolation && interpolation !== 'controller') trajectory.interpolation = interpolation;
  trajectory.samples = samplesFor(duration, 201, 2001);
  return trajectory;
}

const stampKey = (s) => `${s.sec}:${s.nanosec}`;

// A JointState message's stamp: its header's, or its log time where the stamp is zero.
function stampOfRecord(r) {
  const stamp = timeOf(r.message.header?.stamp);
  return isZero(stamp) ? { stamp: fromNanoseconds(BigInt(r.logTime)), byLog: true } : { stamp, byLog: false };
}
const isZero = (stamp) => stamp.sec === 0 && stamp.nanosec === 0;
const CLOCKS_AGREE_NS = 60n * 1000000000n; // header stamps within a minute of the log times: one clock

// The messages of one publisher (one set of names) stamped 0 while its other stamps are on another
// clock than the log's (sim time: the first ones, published before /clock ran): their log time
// would mix the two clocks, so they are left out.
function unstampedOnAnotherClock(records) {
  const zero = records.filter((r) => isZero(timeOf(r.message.header?.stamp)));
  const stamped = records.find((r) => !isZero(timeOf(r.message.header?.stamp)));
  if (!zero.length || !stamped) return [];
  const t = timeOf(stamped.message.header.stamp);
  const offset = BigInt(t.sec) * 1000000000n + BigInt(t.nanosec) - BigInt(stamped.logTime);
  return (offset < 0n ? -offset : offset) > CLOCKS_AGREE_NS ? zero : [];
}

// The publishers of a JointState topic, told apart by the set of joints their messages name: the
// set most messages name (of those that give one of `joints`, the model's, where known), and the
// sets of other joints stamped alike with it (an arm's driver and a wrist's), which the server
// merges at the stamps every set gives. A set joins when it names none of the joints of those
// chosen, gives one of `joints` and keeps at least half of the stamps shared so far; others (a
// gripper's, stamped apart) are left out. Returns the sets chosen (message lists, the largest first), the stamps they share
// (keys) and the messages left out.
export function jointStateSets(records, { joints = null } = {}) {
  const groups = new Map();
  for (const r of records) {
    const names = plain(r.message.name);
    const key = JSON.stringify(names.slice().sort());
    if (!groups.has(key)) groups.set(key, { names, records: [] });
    groups.get(key).records.push(r);
  }
  let unstamped = 0;
  for (const g of groups.values()) {
    const drop = new Set(unstampedOnAnotherClock(g.records));
    unstamped += drop.size;
    if (drop.size) g.records = g.records.filter((r) => !drop.has(r));
  }
  const bySize = [...groups.values()].sort((a, b) => b.records.length - a.records.length);
  const keysOf = (g) => new Set(g.records.map((r) => stampKey(stampOfRecord(r).stamp)));
  // the first: the largest set of the model's joints (a gripper may publish more often), else the largest
  const ofModel = (g) => !joints || g.names.some((n) => joints.has(n));
  const chosen = [bySize.find(ofModel) ?? bySize[0]].filter(Boolean);
  const given = new Set(chosen[0]?.names ?? []);
  let shared = chosen.length ? keysOf(chosen[0]) : new Set();
  for (const g of bySize) {
    if (g === chosen[0] || g.names.some((n) => given.has(n)) || !ofModel(g)) continue;
    const keys = keysOf(g);
    const common = new Set([...shared].filter((k) => keys.has(k)));
    if (common.size < 2 || 2 * common.size < shared.size) continue;
    chosen.push(g);
    for (const n of g.names) given.add(n);
    shared = common;
  }
  const left = records.length - unstamped - chosen.reduce((sum, g) => sum + g.records.length, 0);
  return { sets: chosen.map((g) => g.records), names: [...given], shared, left, unstamped, groups: groups.size };
}

// JointState messages ([{logTime (ns, bigint), message}], in the order recorded) as a request's
// trajectory: their header stamps (the log time where a stamp is zero). The messages of the
// publishers jointStateSets chooses are sent; with more than one, those at the stamps they share
// (what the server merges into one sample each). A topic too large for one request body is sent
// every k-th stamp. `notes` says what was left out.
export function jointStatesRequest(records, { maxBytes = MAX_BODY_BYTES, maxMessages = MAX_MESSAGES, joints = null } = {}) {
  const { sets, shared, left, unstamped, groups } = jointStateSets(records, { joints });
  const notes = [];
  if (left) notes.push(`${left} of ${records.length} messages name other joints (${groups} sets of names): left out`);
  if (unstamped) notes.push(`${plural(unstamped, 'message')} stamped 0 among stamps on another clock than the log's (sim time): left out`);
  const sent = new Set(sets.flat());
  const merged = sets.length > 1;
  let stampedByLog = 0, unshared = 0;
  let states = [];
  for (const r of records) {
    if (!sent.has(r)) continue;
    const { stamp, byLog } = stampOfRecord(r);
    if (merged && !shared.has(stampKey(stamp))) {
      unshared += 1;
      continue;
    }
    if (byLog) stampedByLog += 1;
    const m = r.message;
    states.push({ header: { stamp }, name: plain(m.name), position: plain(m.position), velocity: plain(m.velocity), effort: plain(m.effort) });
  }
  if (merged) notes.push(`the joints of ${sets.length} publishers merged at the ${shared.size} stamps they share` + (unshared ? ` (${plural(unshared, 'message')} at other stamps left out)` : ''));
  if (stampedByLog) notes.push(`${stampedByLog} messages without a header stamp: their log time used`);
  const size = (list) => JSON.stringify(list).length;
  let bytes = size(states);
  if (bytes > maxBytes) {
    // the velocities and efforts first: the server fits the positions
    states = states.map((s) => ({ ...s, velocity: [], effort: [] }));
    bytes = size(states);
    notes.push('velocities and efforts not sent (the request would be too large)');
  }
  let stamps = [...new Set(states.map((s) => stampKey(s.header.stamp)))];
  const step = Math.max(Math.ceil(bytes / maxBytes), Math.ceil(states.length / maxMessages), 1);
  if (step > 1) {
    // every step-th stamp, with each publisher's message at it
    const all = stamps.length;
    stamps = stamps.filter((_, i) => i % step === 0);
    const kept = new Set(stamps);
    states = states.filter((s) => kept.has(stampKey(s.header.stamp)));
    notes.push(`every ${step}${step === 2 ? 'nd' : step === 3 ? 'rd' : 'th'} of ${all} stamps sent (the server takes requests up to 2 MiB)`);
  }
  const [first, last] = [states[0]?.header.stamp, states[states.length - 1]?.header.stamp];
  const span = states.length > 1 ? last.sec - first.sec + (last.nanosec - first.nanosec) * 1e-9 : 0;
  return { trajectory: { type: 'samples', joint_states: states, samples: Math.max(101, Math.min(stamps.length, 2001)) }, notes, duration: span };
}

// --- the file --------------------------------------------------------------------------------

class RecordingError extends Error {}

// An MCAP file (a File or Blob): its topics, and their messages decoded on demand.
export class Recording {
  static async open(file) {
    const lib = await loadLibraries();
    const head = new Uint8Array(await file.slice(0, 16).arrayBuffer());
    if (!lib.mcap.hasMcapPrefix(new DataView(head.buffer))) {
      const sqlite = new TextDecoder().decode(head.subarray(0, 15)) === 'SQLite format 3';
      throw new RecordingError(
        sqlite
          ? `${file.name} is a rosbag2 SQLite bag (.db3), not MCAP: convert it with \`ros2 bag convert\` (storage_id: mcap), or record with \`ros2 bag record -s mcap\``
          : `${file.name} is not an MCAP file (no MCAP magic at its start)`,
      );
    }
    const rec = new Recording(file, lib);
    await rec.index();
    return rec;
  }

  constructor(file, lib) {
    this.file = file;
    this.name = file.name;
    this.lib = lib;
    this.reader = null; // McapIndexedReader, or null when the file has no index (read whole)
    this.channels = new Map(); // id -> channel
    this.schemas = new Map(); // id -> schema
    this.counts = new Map(); // channel id -> message count
    this.compressions = new Map(); // compression -> chunks
    this.streamed = null; // without an index: channel id -> [{logTime, data}]
    this.decodedCache = new Map();
  }

  async index() {
    const { mcap, decompressHandlers } = this.lib;
    const file = this.file;
    const readable = {
      size: async () => BigInt(file.size),
      read: async (offset, length) => new Uint8Array(await file.slice(Number(offset), Number(offset + length)).arrayBuffer()),
    };
    try {
      this.reader = await mcap.McapIndexedReader.Initialize({ readable, decompressHandlers });
    } catch (err) {
      this.reader = null;
      this.indexError = err;
    }
    // messages outside chunks are in no index: such a file is read whole too
    if (this.reader && this.reader.chunkIndexes.length === 0) this.reader = null;
    if (this.reader) {
      for (const [id, c] of this.reader.channelsById) this.channels.set(id, c);
      for (const [id, s] of this.reader.schemasById) this.schemas.set(id, s);
      for (const c of this.reader.chunkIndexes) this.compressions.set(c.compression, (this.compressions.get(c.compression) ?? 0) + 1);
      const stats = this.reader.statistics?.channelMessageCounts;
      if (stats) {
        for (const id of this.channels.keys()) this.counts.set(id, 0); // a channel without messages is not in the statistics
        for (const [id, n] of stats) this.counts.set(id, Number(n));
      } else {
        await this.countMotionMessages();
      }
      return;
    }
    // no summary (a recording cut short): the records in file order
    await this.stream();
  }

  // Without statistics: count the messages of the topics the page analyses (the others stay unknown).
  async countMotionMessages() {
    const topics = [...this.channels.values()].filter((c) => this.kindOfChannel(c)).map((c) => c.topic);
    if (!topics.length) return;
    for (const c of this.channels.values()) if (topics.includes(c.topic)) this.counts.set(c.id, 0);
    this.checkCompressions();
    for await (const m of this.reader.readMessages({ topics })) this.counts.set(m.channelId, (this.counts.get(m.channelId) ?? 0) + 1);
  }

  async stream() {
    const { mcap, decompressHandlers } = this.lib;
    const reader = new mcap.McapStreamReader({ decompressHandlers, includeChunks: true });
    reader.append(new Uint8Array(await this.file.arrayBuffer()));
    this.streamed = new Map();
    try {
      for (let r; (r = reader.nextRecord()); ) {
        if (r.type === 'Schema') this.schemas.set(r.id, r);
        else if (r.type === 'Channel') this.channels.set(r.id, r);
        else if (r.type === 'Chunk') this.compressions.set(r.compression, (this.compressions.get(r.compression) ?? 0) + 1);
        else if (r.type === 'Message') {
          this.counts.set(r.channelId, (this.counts.get(r.channelId) ?? 0) + 1);
          const c = this.channels.get(r.channelId);
          if (c && this.kindOfChannel(c)) {
            if (!this.streamed.has(r.channelId)) this.streamed.set(r.channelId, []);
            this.streamed.get(r.channelId).push({ logTime: r.logTime, data: r.data });
          }
        }
      }
    } catch (err) {
      const compression = /Unsupported compression (\S+)/.exec(err.message)?.[1];
      if (compression) throw this.compressionError(compression);
      if (!this.channels.size) throw new RecordingError(`cannot read ${this.name}: ${err.message}`);
      // a file cut short ends in the middle of a record, which the reader waits for: this is damage
      throw new RecordingError(`${this.name} is damaged after its first ${plural(this.messageCount(), 'message')}: ${err.message}`);
    }
    if (!reader.done()) this.truncated = 'the file ends before its footer';
    for (const id of this.channels.keys()) if (!this.counts.has(id)) this.counts.set(id, 0);
  }

  messageCount() {
    return [...this.counts.values()].reduce((a, b) => a + b, 0);
  }

  compressionError(compression) {
    return new RecordingError(
      `${this.name}: its chunks are compressed with "${compression}", which the page cannot decode (it reads uncompressed, zstd and lz4 chunks): recompress it with \`mcap compress --compression zstd\` or \`mcap decompress\``,
    );
  }

  unsupportedCompressions() {
    return [...this.compressions.keys()].filter((c) => !COMPRESSIONS.includes(c));
  }

  checkCompressions() {
    const bad = this.unsupportedCompressions();
    if (bad.length) throw this.compressionError(bad[0]);
  }

  kindOfChannel(c) {
    return kindOf(this.schemas.get(c.schemaId)?.name);
  }

  // The topics: [{topic, type, kind, count, supported, reason, channelIds}], motions first.
  get topics() {
    const byTopic = new Map();
    for (const c of this.channels.values()) {
      const schema = this.schemas.get(c.schemaId);
      const t = byTopic.get(c.topic) ?? { topic: c.topic, type: rosTypeName(schema?.name ?? '(no schema)'), kind: kindOf(schema?.name), count: 0, counted: true, channelIds: [], reasons: [] };
      t.channelIds.push(c.id);
      if (this.counts.has(c.id)) t.count += this.counts.get(c.id);
      else t.counted = false;
      if (t.kind) {
        if (c.messageEncoding !== 'cdr') t.reasons.push(`its messages are "${c.messageEncoding}", not ROS 2's CDR`);
        else if (schema?.encoding !== 'ros2msg') t.reasons.push(`its schema is "${schema?.encoding}", not ros2msg`);
        else if (!new TextDecoder().decode(schema.data).trim()) t.reasons.push(`its schema (${schema.name}) is empty: the file does not say how its messages are laid out`);
      }
      byTopic.set(c.topic, t);
    }
    const bad = this.unsupportedCompressions();
    const list = [...byTopic.values()].map((t) => {
      const reason = t.reasons[0] ?? (t.kind && bad.length ? this.compressionError(bad[0]).message : '');
      return { topic: t.topic, type: t.type, kind: t.kind, count: t.counted ? t.count : null, supported: !!t.kind && !reason, reason, channelIds: t.channelIds };
    });
    return list.sort((a, b) => (!!b.kind - !!a.kind) || a.topic.localeCompare(b.topic));
  }

  // The decoded messages of a topic, in log-time order: [{logTime, message}].
  async decoded(topic) {
    if (this.decodedCache.has(topic)) return this.decodedCache.get(topic);
    const t = this.topics.find((x) => x.topic === topic);
    if (!t) throw new RecordingError(`${this.name} has no topic ${topic}`);
    if (!t.supported) throw new RecordingError(t.kind ? `${topic}: ${t.reason}` : `${topic} is a ${t.type} topic: the page analyses JointTrajectory, DisplayTrajectory and JointState topics`);
    const readers = new Map();
    const readerOf = (channelId) => {
      if (!readers.has(channelId)) {
        const schema = this.schemas.get(this.channels.get(channelId).schemaId);
        const text = new TextDecoder().decode(schema.data);
        let definitions;
        try {
          definitions = this.lib.parse(text, { ros2: true });
        } catch (err) {
          throw new RecordingError(`${topic}: its schema (${schema.name}) does not parse: ${err.message}`);
        }
        readers.set(channelId, new this.lib.MessageReader(definitions));
      }
      return readers.get(channelId);
    };
    const out = [];
    const take = (channelId, logTime, data) => {
      try {
        out.push({ logTime, message: readerOf(channelId).readMessage(data) });
      } catch (err) {
        if (err instanceof RecordingError) throw err;
        throw new RecordingError(`${topic}: message ${out.length + 1} does not decode as ${t.type}: ${err.message}`);
      }
    };
    if (this.streamed) {
      const all = t.channelIds.flatMap((id) => (this.streamed.get(id) ?? []).map((m) => ({ ...m, channelId: id })));
      all.sort((a, b) => (a.logTime < b.logTime ? -1 : a.logTime > b.logTime ? 1 : 0));
      for (const m of all) take(m.channelId, m.logTime, m.data);
    } else {
      this.checkCompressions();
      try {
        for await (const m of this.reader.readMessages({ topics: [topic] })) take(m.channelId, m.logTime, m.data);
      } catch (err) {
        if (err instanceof RecordingError) throw err;
        const compression = /Unsupported compression (\S+)/.exec(err.message)?.[1];
        throw compression ? this.compressionError(compression) : new RecordingError(`${topic}: cannot read its messages: ${err.message}`);
      }
    }
    this.decodedCache.set(topic, out);
    return out;
  }
}

// --- the panel -------------------------------------------------------------------------------

const logSeconds = (ns, t0) => Number(BigInt(ns) - BigInt(t0)) * 1e-9;

// The Recording section of the editor: the file's motion topics, the message of a trajectory
// topic, the interpolation, the joints against the model's, and Analyse.
export class RecordingPanel {
  // onAnalyse(trajectory, {label}) computes the request; model() is the model shown; matching(names)
  // resolves to the models (id, name) that have every one of those joints; otherBytes() is what the
  // request holds besides its trajectory (a dropped robot's URDF text), within the body's limit too.
  constructor({ onAnalyse, model, matching, onUseModel, otherBytes = () => 0 }) {
    this.onAnalyse = onAnalyse;
    this.otherBytes = otherBytes;
    this.model = model;
    this.matching = matching;
    this.onUseModel = onUseModel;
    this.recording = null;
    this.topic = null;
    this.messages = null; // decoded messages of the topic picked
    this.built = null; // the last trajectory built: {trajectory, notes, topic, kind, message}
    this.opening = null;
    $('recording-topics').addEventListener('change', (e) => {
      if (e.target.name === 'recording-topic') this.select(e.target.value);
    });
    $('recording-message').addEventListener('change', () => this.showMessage());
    $('recording-analyse').addEventListener('click', () => this.analyse());
    $('recording-close').addEventListener('click', () => this.close());
    $('recording-joints').addEventListener('click', (e) => {
      const id = e.target.closest('[data-use-model]')?.dataset.useModel;
      if (id) this.onUseModel?.(id);
    });
  }

  setError(message) {
    const slot = $('recording-error');
    slot.textContent = message ?? '';
    if (message) $('recording-section').open = true;
  }

  // Opens a file: its topics listed, the first motion topic picked.
  async open(file) {
    const section = $('recording-section');
    section.hidden = false;
    section.open = true;
    this.recording = null;
    this.topic = null;
    this.messages = null;
    this.built = null;
    $('recording-name').textContent = file.name;
    $('recording-name').title = `${file.name} · ${fmt(file.size / 1048576, 3)} MiB`;
    $('recording-topics').querySelector('tbody').replaceChildren();
    $('recording-other').textContent = '';
    $('recording-trajectory-fields').hidden = true;
    $('recording-joints').replaceChildren();
    $('recording-analyse').disabled = true;
    $('recording-notes').textContent = '';
    $('recording-topic-info').textContent = '';
    this.setError('');
    $('recording-info').textContent = `reading ${file.name}…`;
    section.scrollIntoView?.({ block: 'nearest' });
    const opening = (this.opening = (async () => {
      try {
        const rec = await Recording.open(file);
        if (this.opening !== opening) return;
        this.recording = rec;
        this.renderTopics();
        // the first motion topic with messages (a topic registered by a recorder may have none)
        const first = rec.topics.find((t) => t.supported && t.count !== 0) ?? rec.topics.find((t) => t.supported);
        const schemaless = rec.topics.filter((t) => t.type === '(no schema)').map((t) => t.topic);
        if (first) await this.select(first.topic);
        else if (!rec.topics.some((t) => t.kind))
          this.setError(`${file.name} has no JointTrajectory, DisplayTrajectory or JointState topic` +
            (schemaless.length ? ` (${schemaless.join(', ')}: no schema in the file, so no type to read them by)` : ''));
        else this.setError(rec.topics.find((t) => t.kind).reason);
      } catch (err) {
        if (this.opening !== opening) return;
        $('recording-info').textContent = '';
        this.setError(err instanceof RecordingError ? err.message : `cannot read ${file.name}: ${err.message}`);
      }
    })());
    return opening;
  }

  close() {
    this.opening = null;
    this.recording = null;
    this.topic = null;
    this.messages = null;
    $('recording-section').hidden = true;
  }

  renderTopics() {
    const rec = this.recording;
    const topics = rec.topics;
    const motions = topics.filter((t) => t.kind);
    const others = topics.filter((t) => !t.kind);
    const tbody = $('recording-topics').querySelector('tbody');
    tbody.replaceChildren(
      ...motions.map((t) => {
        const tr = document.createElement('tr');
        tr.dataset.topic = t.topic;
        tr.dataset.kind = t.kind;
        tr.classList.toggle('unsupported', !t.supported);
        tr.title = t.reason || `${t.topic}: ${t.type}`;
        tr.innerHTML = `<td><input type="radio" name="recording-topic" aria-label="analyse ${escapeHtml(t.topic)}"></td>
          <td class="rtopic">${escapeHtml(t.topic)}</td><td class="rtype">${escapeHtml(KIND_NAMES[t.kind])}</td>
          <td class="num">${t.count == null ? '?' : t.count.toLocaleString('en-US')}</td>`;
        const radio = tr.querySelector('input');
        radio.value = t.topic;
        radio.disabled = !t.supported;
        return tr;
      }),
    );
    const compression = [...rec.compressions.keys()].map((c) => c || 'none').join(', ') || 'none';
    const duration = rec.reader?.statistics ? Number(rec.reader.statistics.messageEndTime - rec.reader.statistics.messageStartTime) * 1e-9 : null;
    $('recording-info').textContent = `${plural(topics.length, 'topic')}${duration != null ? ` · ${fmt(duration, 4)} s` : ''} · chunks: ${compression}${rec.reader ? '' : ' · no index (read whole)'}${rec.truncated ? ` · cut short (${rec.truncated})` : ''}`;
    $('recording-other').textContent = others.length
      ? `not motions: ${others.slice(0, 6).map((t) => `${t.topic} (${t.type})`).join(', ')}${others.length > 6 ? ` and ${others.length - 6} more` : ''}`
      : '';
    $('recording-other').title = others.map((t) => `${t.topic} (${t.type}, ${t.count ?? '?'} messages)`).join('\n');
  }

  async select(topic) {
    const rec = this.recording;
    const t = rec?.topics.find((x) => x.topic === topic);
    if (!t) return;
    this.topic = t;
    this.messages = null;
    this.built = null;
    for (const radio of document.querySelectorAll('#recording-topics input[name="recording-topic"]')) radio.checked = radio.value === topic;
    for (const tr of document.querySelectorAll('#recording-topics tr[data-topic]')) tr.classList.toggle('selected', tr.dataset.topic === topic);
    $('recording-analyse').disabled = true;
    this.setError('');
    $('recording-notes').textContent = '';
    $('recording-trajectory-fields').hidden = t.kind === 'joint_state';
    $('recording-topic-info').textContent = 'decoding…';
    try {
      const messages = await rec.decoded(topic);
      if (this.topic !== t) return;
      this.messages = messages;
    } catch (err) {
      if (this.topic !== t) return;
      $('recording-topic-info').textContent = '';
      this.setError(err.message);
      return;
    }
    if (!this.messages.length) {
      $('recording-topic-info').textContent = '';
      this.setError(`${topic} has no messages`);
      return;
    }
    if (t.kind !== 'joint_state') {
      const t0 = this.messages[0].logTime;
      const select = $('recording-message');
      select.replaceChildren(
        ...this.messages.map((r, i) => {
          const jt = trajectoryOf(t.kind, t.kind === 'display_trajectory' ? displayTrajectoryMessage(r.message) : jointTrajectoryMessage(r.message));
          const last = jt.points[jt.points.length - 1];
          const text = `#${i + 1} at ${fmt(logSeconds(r.logTime, t0), 4)} s · ${plural(jt.points.length, 'point')} · ${fmt(last ? seconds(last.time_from_start) : 0, 4)} s`;
          return new Option(text, String(i));
        }),
      );
      select.value = String(this.messages.length - 1); // the last: the plan that was executed
      select.disabled = this.messages.length < 2;
    }
    this.showMessage();
  }

  // The joint names of the message picked (of the JointState publishers whose messages are sent).
  names() {
    const t = this.topic;
    if (!t || !this.messages?.length) return [];
    if (t.kind === 'joint_state') return this.jointStateSets().names;
    const m = this.messages[Number($('recording-message').value) || 0]?.message ?? {};
    return plain(trajectoryOf(t.kind, m).joint_names);
  }

  // What the message picked (or the JointState topic) gives, and its joints against the model
  // shown (again when the model changes).
  showMessage() {
    const t = this.topic;
    if (!t || !this.messages?.length) return;
    if (t.kind === 'joint_state') {
      this.showJointStates();
    } else {
      const r = this.messages[Number($('recording-message').value)];
      const jt = trajectoryOf(t.kind, t.kind === 'display_trajectory' ? displayTrajectoryMessage(r.message) : jointTrajectoryMessage(r.message));
      const p = jt.points;
      const withV = p.length && p.every((x) => x.velocities.length), withA = withV && p.every((x) => x.accelerations.length);
      $('recording-topic-info').textContent = `${plural(jt.joint_names.length, 'joint')} · ${plural(p.length, 'point')} · positions${withV ? ', velocities' : ''}${withA ? ', accelerations' : ''}${t.kind === 'display_trajectory' && r.message.trajectory?.length > 1 ? ` · the first of its ${r.message.trajectory.length} trajectories` : ''}`;
      $('recording-interpolation').title = `controller: as ros2_control's joint_trajectory_controller (${withA ? 'quintic' : withV ? 'cubic' : 'linear'} segments for these points); smooth: a smoothing spline; spline: the waypoint spline through the points`;
    }
    $('recording-analyse').disabled = t.kind === 'joint_state' && this.jointStateSets().shared.size < 2;
    this.showJoints();
  }

  // The publishers of the JointState topic picked whose messages are sent (jointStateSets), for
  // the model shown.
  jointStateSets() {
    return jointStateSets(this.messages, { joints: this.modelJoints() });
  }

  // The model's joints a message may name: its coordinates and its mimic joints (the server
  // takes a mimic joint's values for its leader's).
  modelJoints() {
    const model = this.model();
    return model?.joints ? new Set([...model.joints, ...(model.mimic ?? [])].map((j) => j.name)) : null;
  }

  // What the JointState topic picked gives: its messages, their rate, the publishers merged and
  // the messages left out.
  showJointStates() {
    const { sets, shared, left, groups } = this.jointStateSets();
    const m = sets[0];
    const span = logSeconds(m[m.length - 1].logTime, m[0].logTime);
    const merged = sets.length > 1 ? ` · ${sets.length} publishers of other joints merged at ${plural(shared.size, 'shared stamp')}` : '';
    const others = left ? ` · ${plural(left, 'message')} of other joints (${groups - sets.length} other set${groups - sets.length > 1 ? 's' : ''} of names) left out` : '';
    $('recording-topic-info').textContent = `${plural(m.length, 'message')} over ${fmt(span, 4)} s${span > 0 ? ` (${fmt((m.length - 1) / span, 3)} Hz)` : ''}${merged}${others}`;
    if (m.length < 2) this.setError(`${this.topic.topic} has one message${left ? ' of these joints' : ''}: a JointState topic needs two or more`);
  }

  // The message's joints against the model shown; a model that has them all, if this one has not.
  async showJoints() {
    const names = this.names();
    const host = $('recording-joints');
    const model = this.model();
    const known = this.modelJoints() ?? new Set();
    const matched = names.filter((n) => known.has(n));
    const list = (xs) => escapeHtml(xs.slice(0, 6).join(', ') + (xs.length > 6 ? ` … (${xs.length})` : ''));
    if (!names.length) {
      host.innerHTML = '';
      return;
    }
    const unmatched = names.filter((n) => !known.has(n));
    let html = `joints ${list(names)}: `;
    if (!unmatched.length) html += `<span class="ok">all ${names.length} are joints of ${escapeHtml(model?.name ?? '')}</span>`;
    else html += `<span class="warn">${matched.length ? `${unmatched.length} of ${names.length} (${list(unmatched)}) are not` : 'none are'} joints of ${escapeHtml(model?.name ?? 'this model')}</span>`;
    host.innerHTML = html;
    host.dataset.matched = String(matched.length);
    host.dataset.names = String(names.length);
    if (!unmatched.length || !this.matching) return;
    const token = (this.jointsToken = {});
    const models = await this.matching(names).catch(() => []);
    if (this.jointsToken !== token || !models.length) return;
    const m = models[0];
    host.insertAdjacentHTML('beforeend', ` — <button type="button" class="link-button" data-use-model="${escapeHtml(m.id)}">use ${escapeHtml(m.name)}</button>`);
  }

  // Builds the request's trajectory of the topic and message picked, and hands it on.
  build() {
    const t = this.topic;
    if (!t || !this.messages?.length) return null;
    if (t.kind === 'joint_state') {
      const maxBytes = Math.max(MAX_BODY_BYTES - this.otherBytes(), 64 * 1024); // a URDF near the limit: the server names it
      const { trajectory, notes, duration } = jointStatesRequest(this.messages, { joints: this.modelJoints(), maxBytes });
      return { trajectory, notes, topic: t.topic, kind: t.kind, label: `${t.topic} · ${plural(trajectory.joint_states.length, 'JointState')} · ${fmt(duration, 4)} s` };
    }
    const index = Number($('recording-message').value);
    const trajectory = trajectoryRequest(t.kind, this.messages[index].message, { interpolation: $('recording-interpolation').value });
    return { trajectory, notes: [], topic: t.topic, kind: t.kind, message: index, label: `${t.topic} #${index + 1}` };
  }

  async analyse() {
    const built = this.build();
    if (!built) return;
    this.built = built;
    $('recording-notes').textContent = built.notes.join('; ');
    await this.onAnalyse?.(built.trajectory, built);
  }

  // What the panel shows, for the tests.
  info() {
    return {
      name: this.recording?.name ?? null,
      topics: this.recording ? this.recording.topics.map(({ channelIds, ...t }) => t) : [],
      compressions: this.recording ? Object.fromEntries(this.recording.compressions) : {},
      topic: this.topic?.topic ?? null,
      messages: this.messages?.length ?? 0,
      message: this.topic && this.topic.kind !== 'joint_state' ? Number($('recording-message').value) : null,
      error: $('recording-error').textContent,
      joints: $('recording-joints').textContent,
      built: this.built && { ...this.built },
    };
  }
}
