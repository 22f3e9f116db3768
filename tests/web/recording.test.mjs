// Browser tests of recordings: a ROS 2 bag in MCAP, written here with @mcap/core's McapWriter
// (schemas as rosbag2 stores them, messages CDR-encoded by @foxglove/rosmsg2-serialization), is
// opened in the page (file input and drop), its motion topics listed, and each analysed: the
// page turns the topic into an energy request and computes it against the real `appell serve`.
// The numbers come from the page (the request it built, uPlot's data) and are compared with the
// API's answer to the same request and with the motion that was recorded.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { createRequire } from 'node:module';
import path from 'node:path';
import { liveServerAndBrowser, openPage, idle, postEnergy, WEB } from './harness.mjs';

const require = createRequire(path.join(WEB, 'package.json'));
const { McapWriter, TempBuffer } = require('@mcap/core');
const { parse } = require('@foxglove/rosmsg');
const { MessageWriter } = require('@foxglove/rosmsg2-serialization');
const lz4js = require('lz4js');

const live = liveServerAndBrowser();

// --- message definitions, concatenated as rosbag2 stores them ------------------------------

const SEPARATOR = `${'='.repeat(80)}\n`;
const MSG = {
  'builtin_interfaces/Time': 'int32 sec\nuint32 nanosec\n',
  'builtin_interfaces/Duration': 'int32 sec\nuint32 nanosec\n',
  'std_msgs/Header': 'builtin_interfaces/Time stamp\nstring frame_id\n',
  'std_msgs/String': 'string data\n',
  'sensor_msgs/JointState': 'std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n',
  'trajectory_msgs/JointTrajectory': 'std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n',
  'trajectory_msgs/JointTrajectoryPoint':
    'float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\nbuiltin_interfaces/Duration time_from_start\n',
  'trajectory_msgs/MultiDOFJointTrajectory': 'std_msgs/Header header\nstring[] joint_names\nMultiDOFJointTrajectoryPoint[] points\n',
  'trajectory_msgs/MultiDOFJointTrajectoryPoint':
    'geometry_msgs/Transform[] transforms\ngeometry_msgs/Twist[] velocities\ngeometry_msgs/Twist[] accelerations\nbuiltin_interfaces/Duration time_from_start\n',
  'geometry_msgs/Transform': 'Vector3 translation\nQuaternion rotation\n',
  'geometry_msgs/Vector3': 'float64 x\nfloat64 y\nfloat64 z\n',
  'geometry_msgs/Quaternion': 'float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n',
  'geometry_msgs/Twist': 'Vector3 linear\nVector3 angular\n',
  'geometry_msgs/Wrench': 'Vector3 force\nVector3 torque\n',
  'geometry_msgs/Pose': 'Point position\nQuaternion orientation\n',
  'geometry_msgs/Point': 'float64 x\nfloat64 y\nfloat64 z\n',
  'sensor_msgs/MultiDOFJointState':
    'std_msgs/Header header\nstring[] joint_names\ngeometry_msgs/Transform[] transforms\ngeometry_msgs/Twist[] twist\ngeometry_msgs/Wrench[] wrench\n',
  'moveit_msgs/DisplayTrajectory': '# The model id for which this path has been generated\nstring model_id\nRobotTrajectory[] trajectory\nRobotState trajectory_start\n',
  'moveit_msgs/RobotTrajectory': 'trajectory_msgs/JointTrajectory joint_trajectory\ntrajectory_msgs/MultiDOFJointTrajectory multi_dof_joint_trajectory\n',
  'moveit_msgs/RobotState':
    'sensor_msgs/JointState joint_state\nsensor_msgs/MultiDOFJointState multi_dof_joint_state\nAttachedCollisionObject[] attached_collision_objects\nbool is_diff\n',
  'moveit_msgs/AttachedCollisionObject':
    'string link_name\nCollisionObject object\nstring[] touch_links\ntrajectory_msgs/JointTrajectory detach_posture\nfloat64 weight\n',
  'moveit_msgs/CollisionObject':
    'std_msgs/Header header\ngeometry_msgs/Pose pose\nstring id\nobject_recognition_msgs/ObjectType type\nshape_msgs/SolidPrimitive[] primitives\n' +
    'geometry_msgs/Pose[] primitive_poses\nshape_msgs/Mesh[] meshes\ngeometry_msgs/Pose[] mesh_poses\nshape_msgs/Plane[] planes\n' +
    'geometry_msgs/Pose[] plane_poses\nstring[] subframe_names\ngeometry_msgs/Pose[] subframe_poses\n' +
    'byte ADD=0\nbyte REMOVE=1\nbyte APPEND=2\nbyte MOVE=3\nbyte operation\n',
  'object_recognition_msgs/ObjectType': 'string key\nstring db\n',
  'shape_msgs/SolidPrimitive': 'uint8 BOX=1\nuint8 SPHERE=2\nuint8 CYLINDER=3\nuint8 CONE=4\nuint8 type\nfloat64[<=3] dimensions\n',
  'shape_msgs/Mesh': 'MeshTriangle[] triangles\ngeometry_msgs/Point[] vertices\n',
  'shape_msgs/MeshTriangle': 'uint32[3] vertex_indices\n',
  'shape_msgs/Plane': 'float64[4] coef\n',
};

// The schema text of `type` (pkg/Type): its own definition, then every type it uses once.
function schemaText(type) {
  const order = [];
  const visit = (t) => {
    if (order.includes(t)) return;
    order.push(t);
    const pkg = t.split('/')[0];
    for (const line of MSG[t].split('\n')) {
      const field = /^([A-Za-z][\w/]*)(\[[^\]]*\])?\s+\w+/.exec(line.trim())?.[1];
      if (!field || /^(bool|byte|u?int(8|16|32|64)|float(32|64)|string|char)$/.test(field)) continue;
      const ref = field.includes('/') ? field : `${pkg}/${field}`;
      assert.ok(MSG[ref], `no definition of ${ref}`);
      visit(ref);
    }
  };
  visit(type);
  return [MSG[type], ...order.slice(1).map((t) => `${SEPARATOR}MSG: ${t}\n${MSG[t]}`)].join('');
}

// --- the motion recorded -----------------------------------------------------------------------

const JOINTS = ['joint_1', 'joint_2', 'joint_3', 'joint_4', 'joint_5'];
const AMPLITUDE = [0.6, 0.3, 0.5, 0.8, 0.4];
const FREQUENCY = [0.5, 0.7, 0.4, 0.9, 0.6]; // Hz
const PHASE = [0, 0.4, 1.1, -0.7, 2];
const OFFSET = [0.1, 0.2, -0.3, 0, 0.5];
const q = (j, t) => OFFSET[j] + AMPLITUDE[j] * Math.sin(2 * Math.PI * FREQUENCY[j] * t + PHASE[j]);
const qd = (j, t) => AMPLITUDE[j] * 2 * Math.PI * FREQUENCY[j] * Math.cos(2 * Math.PI * FREQUENCY[j] * t + PHASE[j]);
const STATES = 200; // at 100 Hz
const START_NS = 1700000000n * 1000000000n + 123456789n;
const nsAt = (t) => START_NS + BigInt(Math.round(t * 1e9));
const stampOf = (ns) => ({ sec: Number(ns / 1000000000n), nanosec: Number(ns % 1000000000n) });

// A fixed shuffle per message (a small LCG), so the names come in every order.
function shuffled(names, seed) {
  const out = names.slice();
  let s = seed * 2654435761 + 1;
  for (let i = out.length - 1; i > 0; --i) {
    s = (s * 1103515245 + 12345) % 2147483648;
    const k = s % (i + 1);
    [out[i], out[k]] = [out[k], out[i]];
  }
  return out;
}

// The trajectories: joint names in another order than the model's, positions and velocities.
const TRAJECTORY_NAMES = ['joint_3', 'joint_1', 'joint_5', 'joint_2', 'joint_4'];
function plan(scale) {
  return {
    header: { stamp: { sec: 0, nanosec: 0 }, frame_id: 'base_link' },
    joint_names: TRAJECTORY_NAMES,
    points: [0, 0.5, 1, 1.5, 2].map((t, k) => ({
      positions: TRAJECTORY_NAMES.map((n, i) => scale * Math.sin(t + i) * (k === 0 || k === 4 ? 0 : 1) + 0.1 * i),
      velocities: TRAJECTORY_NAMES.map((n, i) => (k === 0 || k === 4 ? 0 : scale * Math.cos(t + i) * 0.5)),
      accelerations: [],
      effort: [],
      time_from_start: { sec: Math.floor(t), nanosec: Math.round((t % 1) * 1e9) },
    })),
  };
}
const PLANS = [plan(0.2), plan(0.6)];
const DISPLAY = {
  model_id: 'fanuc_lrmate200ic5h',
  trajectory: [
    {
      joint_trajectory: {
        header: { stamp: { sec: 0, nanosec: 0 }, frame_id: 'base_link' },
        joint_names: JOINTS,
        points: [0.25, 0.75, 1.25].map((t, k) => ({
          positions: JOINTS.map((n, i) => 0.1 * (k + 1) * (i + 1)),
          velocities: [],
          accelerations: [],
          effort: [],
          time_from_start: { sec: Math.floor(t), nanosec: Math.round((t % 1) * 1e9) },
        })),
      },
      multi_dof_joint_trajectory: { header: { stamp: { sec: 0, nanosec: 0 }, frame_id: '' }, joint_names: [], points: [] },
    },
  ],
  trajectory_start: {
    joint_state: { header: { stamp: { sec: 0, nanosec: 0 }, frame_id: '' }, name: ['joint_2', 'joint_1'], position: [0.05, -0.05], velocity: [], effort: [] },
    multi_dof_joint_state: { header: { stamp: { sec: 0, nanosec: 0 }, frame_id: '' }, joint_names: [], transforms: [], twist: [], wrench: [] },
    attached_collision_objects: [],
    is_diff: false,
  },
};

// --- chunk compressions ------------------------------------------------------------------------

// zstd: the zstd tool where there is one; else a frame of raw (stored) blocks, which is zstd too.
function zstd(data) {
  const run = spawnSync('zstd', ['-q', '-c', '-3'], { input: data, maxBuffer: 1 << 26 });
  if (run.status === 0 && run.stdout.length) return new Uint8Array(run.stdout);
  const blocks = [];
  for (let at = 0; at < data.length || at === 0; at += 1 << 17) {
    const part = data.subarray(at, Math.min(data.length, at + (1 << 17)));
    const last = at + (1 << 17) >= data.length ? 1 : 0;
    const head = last | (part.length << 3);
    blocks.push(Uint8Array.of(head & 0xff, (head >> 8) & 0xff, (head >> 16) & 0xff), part);
    if (last) break;
  }
  const size = new Uint8Array(8);
  new DataView(size.buffer).setBigUint64(0, BigInt(data.length), true);
  return new Uint8Array(Buffer.concat([Uint8Array.of(0x28, 0xb5, 0x2f, 0xfd, 0xe0), size, ...blocks]));
}

// lz4 (frame format): the lz4 tool where there is one, else lz4js.
function lz4(data) {
  const run = spawnSync('lz4', ['-q', '-c'], { input: data, maxBuffer: 1 << 26 });
  if (run.status === 0 && run.stdout.length) return new Uint8Array(run.stdout);
  return Uint8Array.from(lz4js.compress(data));
}

const COMPRESS = {
  zstd: (d) => ({ compression: 'zstd', compressedData: zstd(d) }),
  lz4: (d) => ({ compression: 'lz4', compressedData: lz4(d) }),
  bz2: (d) => ({ compression: 'bz2', compressedData: d }), // a label the page has no decoder for
  none: undefined,
};

// --- the recording ---------------------------------------------------------------------------

// publishers: 1, every joint in one JointState message; 2, joints 1–3 and 4–5 in two messages
// of one stamp (an arm's driver and a wrist's), logged apart.
async function recording({ compression = 'zstd', statistics = true, publishers = 1 } = {}) {
  const buffer = new TempBuffer();
  const writer = new McapWriter({ writable: buffer, chunkSize: 8192, compressChunk: COMPRESS[compression], useStatistics: statistics });
  await writer.start({ profile: 'ros2', library: 'appell test (rosbag2 layout)' });
  const channel = async (topic, type) => {
    const [pkg, name] = type.split('/');
    const text = schemaText(type);
    const schemaId = await writer.registerSchema({ name: `${pkg}/msg/${name}`, encoding: 'ros2msg', data: new TextEncoder().encode(text) });
    const id = await writer.registerChannel({ topic, schemaId, messageEncoding: 'cdr', metadata: new Map([['offered_qos_profiles', '']]) });
    return { id, writer: new MessageWriter(parse(text, { ros2: true })) };
  };
  const states = await channel('/joint_states', 'sensor_msgs/JointState');
  const trajectories = await channel('/arm_controller/joint_trajectory', 'trajectory_msgs/JointTrajectory');
  const display = await channel('/display_planned_path', 'moveit_msgs/DisplayTrajectory');
  const chatter = await channel('/chatter', 'std_msgs/String');
  const messages = [];
  const add = (c, logTime, message) => messages.push({ channelId: c.id, logTime, publishTime: logTime, data: c.writer.writeMessage(message) });
  for (let i = 0; i < STATES; ++i) {
    const t = i / 100;
    const ns = nsAt(t);
    const parts = publishers === 1 ? [JOINTS] : [JOINTS.slice(0, 3), JOINTS.slice(3)];
    parts.forEach((part, k) => {
      const names = shuffled(part, i);
      const index = names.map((n) => JOINTS.indexOf(n));
      // every 40th message has no header stamp (the page uses its log time)
      add(states, ns + BigInt(500 * k), {
        header: { stamp: i % 40 === 7 ? { sec: 0, nanosec: 0 } : stampOf(ns), frame_id: '' },
        name: names,
        position: index.map((j) => q(j, t)),
        velocity: index.map((j) => qd(j, t)),
        effort: index.map((j) => 10 * j),
      });
    });
    // a second publisher of the topic, for a gripper the arm model does not have
    if (i % 20 === 3) add(states, ns + 1000n, { header: { stamp: stampOf(ns + 1000n), frame_id: '' }, name: ['finger_joint'], position: [0.01], velocity: [], effort: [] });
    if (i % 50 === 0) add(chatter, ns + 2000n, { data: `t = ${t}` });
  }
  add(trajectories, nsAt(0.3), PLANS[0]);
  add(display, nsAt(0.4), DISPLAY);
  add(trajectories, nsAt(1.2), PLANS[1]);
  messages.sort((a, b) => (a.logTime < b.logTime ? -1 : a.logTime > b.logTime ? 1 : 0));
  let sequence = 0;
  for (const m of messages) await writer.addMessage({ ...m, sequence: sequence++ });
  await writer.end();
  return Buffer.from(buffer.get());
}

// The JSON a JointTrajectory becomes in the request: its joint names and points.
const requestMessage = (m) => ({
  joint_names: m.joint_names,
  points: m.points.map((p) => ({ positions: p.positions, velocities: p.velocities, accelerations: p.accelerations, effort: p.effort, time_from_start: p.time_from_start })),
});
const seconds = (d) => d.sec + d.nanosec * 1e-9;

// The series `first + j` of a chart as uPlot plots them, at the current result's own times (a
// ghost of other times puts gaps between them): [[time, q_j…] per sample].
function plottedRows(page, chart, first, joints) {
  return page.evaluate(
    ({ chart, first, joints }) => {
      const rows = [];
      for (let i = 0; window.appell.plotted(chart, 0, i) !== undefined; ++i) {
        const row = Array.from({ length: joints }, (_, j) => window.appell.plotted(chart, first + j, i));
        if (row.every((v) => v != null)) rows.push([window.appell.plotted(chart, 0, i), ...row]);
      }
      return rows;
    },
    { chart, first, joints },
  );
}
const apiRows = (body) => body.time.map((t, i) => [t, ...body.q[i]]);

async function startPage() {
  const opened = await openPage(live.browser.context, live.server.url);
  await idle(opened.page);
  assert.equal(await opened.page.inputValue('#model-select'), 'fanuc_lrmate200ic5h');
  return opened;
}

// Waits until the recording is read and its first motion topic decoded (or an error shown).
async function recordingRead(page, name) {
  await page.waitForFunction((name) => {
    const r = window.appell.recording();
    return r.name === name && (r.error || r.messages > 0);
  }, name);
  return page.evaluate(() => window.appell.recording());
}

async function pick(page, topic) {
  await page.check(`#recording-topics tr[data-topic="${topic}"] input[type=radio]`);
  await page.waitForFunction((topic) => {
    const r = window.appell.recording();
    return r.topic === topic && (r.error || r.messages > 0);
  }, topic);
  return page.evaluate(() => window.appell.recording());
}

async function analyse(page) {
  await page.click('#recording-analyse');
  await page.waitForFunction(() => window.appell.state.request && !window.appell.state.busy);
  await idle(page);
  return page.evaluate(() => ({ request: window.appell.state.request, error: window.appell.state.error }));
}

// Drops files on an element as a user's drag from the desktop does (a DataTransfer of Files).
async function drop(page, selector, files) {
  const dataTransfer = await page.evaluateHandle((files) => {
    const dt = new DataTransfer();
    for (const f of files) dt.items.add(new File([Uint8Array.from(atob(f.base64), (c) => c.charCodeAt(0))], f.name));
    return dt;
  }, files.map((f) => ({ name: f.name, base64: f.buffer.toString('base64') })));
  await page.dispatchEvent(selector, 'dragover', { dataTransfer });
  await page.dispatchEvent(selector, 'drop', { dataTransfer });
}

test('a rosbag2 MCAP (zstd chunks) from the file input: its motion topics listed; the JointState topic analysed follows the recorded motion, as the API computes it', async () => {
  const { page, problems } = await startPage();
  const file = await recording({ compression: 'zstd' });
  const [chooser] = await Promise.all([page.waitForEvent('filechooser'), page.click('#open-recording')]);
  await chooser.setFiles({ name: 'arm.mcap', mimeType: 'application/octet-stream', buffer: file });
  const info = await recordingRead(page, 'arm.mcap');
  assert.equal(info.error, '');
  assert.ok(info.compressions.zstd > 1, `chunks: ${JSON.stringify(info.compressions)}`);
  const topics = Object.fromEntries(info.topics.map((t) => [t.topic, t]));
  assert.deepEqual(
    info.topics.map((t) => [t.topic, t.type, t.kind, t.count, t.supported]),
    [
      ['/arm_controller/joint_trajectory', 'trajectory_msgs/msg/JointTrajectory', 'joint_trajectory', 2, true],
      ['/display_planned_path', 'moveit_msgs/msg/DisplayTrajectory', 'display_trajectory', 1, true],
      ['/joint_states', 'sensor_msgs/msg/JointState', 'joint_state', STATES + 10, true],
      ['/chatter', 'std_msgs/msg/String', null, 4, false],
    ],
  );
  assert.ok(topics['/joint_states']);
  // the table: the three motion topics with their type and count; the others named below it
  const rows = await page.$$eval('#recording-topics tbody tr', (trs) => trs.map((tr) => [...tr.querySelectorAll('td')].slice(1).map((td) => td.textContent.trim())));
  assert.deepEqual(rows, [
    ['/arm_controller/joint_trajectory', 'JointTrajectory', '2'],
    ['/display_planned_path', 'DisplayTrajectory', '1'],
    ['/joint_states', 'JointState', String(STATES + 10)],
  ]);
  assert.match(await page.textContent('#recording-other'), /\/chatter \(std_msgs\/msg\/String\)/);
  assert.match(await page.textContent('#recording-info'), /chunks: zstd/);

  const picked = await pick(page, '/joint_states');
  assert.equal(picked.messages, STATES + 10);
  assert.match(picked.joints, /all 5 are joints of FANUC/);
  assert.ok(await page.isHidden('#recording-trajectory-fields'));
  const { request, error } = await analyse(page);
  assert.equal(error, null);
  assert.equal(request.model, 'fanuc_lrmate200ic5h');
  const t = request.trajectory;
  assert.equal(t.type, 'samples');
  // the arm's 200 messages in the order recorded, names as they came; the gripper's left out
  assert.equal(t.joint_states.length, STATES);
  assert.deepEqual(t.joint_states[11].name, shuffled(JOINTS, 11));
  assert.deepEqual(t.joint_states[11].position, shuffled(JOINTS, 11).map((n) => q(JOINTS.indexOf(n), 0.11)));
  assert.deepEqual(t.joint_states[11].header.stamp, stampOf(nsAt(0.11)));
  assert.deepEqual(t.joint_states[47].header.stamp, stampOf(nsAt(0.47)), 'a zero stamp: the log time');
  assert.match(await page.textContent('#recording-notes'), /10 of 210 messages name other joints/);
  assert.match(await page.textContent('#recording-notes'), /5 messages without a header stamp/);

  // what the page plots is the API's answer to the request it built…
  const api = await postEnergy(live.server, request);
  assert.equal(api.status, 200, JSON.stringify(api.body.error));
  assert.deepEqual(await plottedRows(page, 'motion-q', 1, 5), apiRows(api.body));
  const energy = await plottedRows(page, 'energy-2', 1, 1);
  assert.deepEqual(energy.map((r) => r[1]), api.body.energy['2']);
  // …and follows the motion recorded (the fit's residual is tiny: no noise was recorded)
  assert.deepEqual(api.body.joints.map((j) => j.name ?? j), JOINTS);
  let worst = 0;
  api.body.time.forEach((time, i) => JOINTS.forEach((_, j) => (worst = Math.max(worst, Math.abs(api.body.q[i][j] - q(j, time))))));
  assert.ok(worst < 2e-3, `q differs from the recorded motion by up to ${worst} rad`);
  const last = api.body.time[api.body.time.length - 1];
  assert.ok(Math.abs(last - (STATES - 1) / 100) < 1e-6, `the fit ends at ${last} s`);
  assert.match(await page.textContent('#other-trajectory'), /200 JointState messages/);
  assert.match(await page.textContent('#summary .fit-report'), /fit residual RMS: .* · stamps every 10 ms/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a JointState topic of two publishers (joints 1–3 and 4–5, stamped alike): merged at their stamps, the motion as with one publisher', async () => {
  const { page, problems } = await startPage();
  await page.setInputFiles('#recording-file', { name: 'split.mcap', mimeType: 'application/octet-stream', buffer: await recording({ publishers: 2 }) });
  assert.equal((await recordingRead(page, 'split.mcap')).error, '');
  const picked = await pick(page, '/joint_states');
  assert.equal(picked.messages, 2 * STATES + 10);
  assert.match(picked.joints, /all 5 are joints of FANUC/);
  assert.match(await page.textContent('#recording-topic-info'), /2 publishers of other joints merged at 195 shared stamps · 10 messages of other joints/);
  const { request, error } = await analyse(page);
  assert.equal(error, null);
  // both publishers' messages at the 195 stamps they share; those without a stamp (logged apart) and the gripper's left out
  const states = request.trajectory.joint_states;
  assert.equal(states.length, 2 * (STATES - 5));
  assert.deepEqual(states[20].name, shuffled(JOINTS.slice(0, 3), 11)); // i = 11: the 12th stamp, the 8th (i = 7) has none
  assert.deepEqual(states[21].name, shuffled(JOINTS.slice(3), 11));
  assert.deepEqual(states[21].header.stamp, stampOf(nsAt(0.11)));
  const notes = await page.textContent('#recording-notes');
  assert.match(notes, /the joints of 2 publishers merged at the 195 stamps they share \(10 messages at other stamps left out\)/);
  assert.match(notes, /10 of 410 messages name other joints/);

  const api = await postEnergy(live.server, request);
  assert.equal(api.status, 200, JSON.stringify(api.body.error));
  assert.deepEqual(api.body.warnings ?? [], [], 'no joint held');
  assert.deepEqual(await plottedRows(page, 'motion-q', 1, 5), apiRows(api.body));
  let worst = 0;
  api.body.time.forEach((time, i) => JOINTS.forEach((_, j) => (worst = Math.max(worst, Math.abs(api.body.q[i][j] - q(j, time))))));
  assert.ok(worst < 2e-3, `q differs from the recorded motion by up to ${worst} rad`);
  // the same, to the bit, as one publisher's messages of every joint at those stamps
  const whole = [];
  for (let i = 0; i < STATES; ++i) {
    if (i % 40 === 7) continue;
    const names = shuffled(JOINTS, i);
    const index = names.map((n) => JOINTS.indexOf(n));
    whole.push({ header: { stamp: stampOf(nsAt(i / 100)) }, name: names, position: index.map((j) => q(j, i / 100)), velocity: [], effort: [] });
  }
  const single = await postEnergy(live.server, { ...request, trajectory: { ...request.trajectory, joint_states: whole } });
  assert.equal(single.status, 200, JSON.stringify(single.body.error));
  assert.deepEqual(api.body.q, single.body.q);
  assert.deepEqual(api.body.energy, single.body.energy);
  assert.deepEqual(problems, []);
  await page.close();
});

test('JointState publishers: a set of other joints stamped alike joins only with the model\'s joints and most of the stamps; a topic too large goes every k-th stamp, each publisher\'s message at it', async () => {
  const { page, problems } = await startPage();
  const result = await page.evaluate(async () => {
    const { jointStatesRequest, jointStateSets } = await import('./js/recording.js');
    const at = (i, name) => ({ logTime: BigInt(i) * 10000000n + 1n, message: { header: { stamp: { sec: 100, nanosec: i * 10000000 } }, name, position: name.map(() => i), velocity: [], effort: [] } });
    const records = [];
    for (let i = 0; i < 40; ++i) {
      records.push(at(i, ['a', 'b']));
      if (i % 4 !== 1) records.push(at(i, ['c'])); // a wrist's driver: 30 of the 40 stamps
      if (i % 8 === 0) records.push(at(i, ['finger'])); // a gripper's, stamped alike at an eighth of the rate
      if (i % 10 === 0) records.push(at(i, ['b', 'x'])); // overlaps the arm's
    }
    // a gripper publishing more often than the arm: the arm's set still comes first for its model
    const busy = records.slice();
    for (let i = 0; i < 100; ++i) busy.push({ ...at(i % 40, ['g1']), logTime: BigInt(i) });
    const arm = new Set(['a', 'b', 'c']);
    const names = (o) => jointStateSets(records, o).names;
    const small = jointStatesRequest(records, { joints: arm, maxMessages: 20 });
    return {
      withModel: names({ joints: arm }),
      noModel: names({}),
      gripperModel: names({ joints: new Set(['a', 'b', 'finger']) }),
      busyGripper: jointStateSets(busy, { joints: arm }).names,
      shared: jointStateSets(records, { joints: arm }).shared.size,
      small: small.trajectory.joint_states.map((m) => `${m.name.join('')}@${m.header.stamp.nanosec / 1e7}`),
      samples: small.trajectory.samples,
      notes: small.notes,
    };
  });
  assert.deepEqual(result.withModel, ['a', 'b', 'c']);
  assert.deepEqual(result.noModel, ['a', 'b', 'c'], 'the gripper would keep 4 of the 30 shared stamps');
  assert.deepEqual(result.gripperModel, ['a', 'b'], 'the wrist gives none of the model\'s joints');
  assert.equal(result.shared, 30);
  assert.deepEqual(result.busyGripper, ['a', 'b', 'c']);
  // 60 messages at the 30 stamps (i mod 4 ≠ 1), at most 20 messages: every 3rd stamp, with both messages
  assert.deepEqual(result.small, [0, 4, 8, 12, 16, 20, 24, 28, 32, 36].flatMap((i) => [`ab@${i}`, `c@${i}`]));
  assert.equal(result.samples, 101);
  assert.deepEqual(result.notes, [
    '9 of 79 messages name other joints (4 sets of names): left out',
    'the joints of 2 publishers merged at the 30 stamps they share (10 messages at other stamps left out)',
    'every 3rd of 30 stamps sent (the server takes requests up to 2 MiB)',
  ]);
  assert.deepEqual(problems, []);
  await page.close();
});

test('the JointTrajectory topic: the last message by default, another one picked, its q at the points are the message’s positions; the DisplayTrajectory from its start state', async () => {
  const { page, problems } = await startPage();
  await page.setInputFiles('#recording-file', { name: 'plans.mcap', mimeType: 'application/octet-stream', buffer: await recording({ compression: 'none' }) });
  const info = await recordingRead(page, 'plans.mcap');
  assert.equal(info.error, '');
  assert.equal(info.topic, '/arm_controller/joint_trajectory', 'the first motion topic is picked');
  assert.equal(info.message, 1, 'the last message');
  assert.ok(await page.isVisible('#recording-trajectory-fields'));
  const options = await page.$$eval('#recording-message option', (os) => os.map((o) => o.textContent));
  assert.deepEqual(options, ['#1 at 0 s · 5 points · 2 s', '#2 at 0.9 s · 5 points · 2 s']);

  let { request, error } = await analyse(page);
  assert.equal(error, null);
  assert.deepEqual(request.trajectory, { type: 'joint_trajectory', message: requestMessage(PLANS[1]), samples: 201 });
  let api = await postEnergy(live.server, request);
  assert.equal(api.status, 200, JSON.stringify(api.body.error));
  assert.deepEqual(await plottedRows(page, 'motion-q', 1, 5), apiRows(api.body));
  // at each point's time the arm is where the message puts it (joints matched by name)
  for (const p of PLANS[1].points) {
    const i = api.body.time.findIndex((x) => Math.abs(x - seconds(p.time_from_start)) < 1e-9);
    assert.ok(i >= 0, `a sample at ${seconds(p.time_from_start)} s`);
    TRAJECTORY_NAMES.forEach((n, k) => assert.ok(Math.abs(api.body.q[i][JOINTS.indexOf(n)] - p.positions[k]) < 1e-12, `${n} at ${seconds(p.time_from_start)} s`));
  }
  assert.ok(api.body.summary.jumps, 'the controller’s jumps are in the response');
  const jumps = Number(await page.getAttribute('#summary [data-jumps]', 'data-jumps'));
  assert.equal(jumps, api.body.summary.jumps.count);
  assert.match(await page.textContent('#summary .fit-report'), /^5 points, controller interpolation \(cubic segments\)/);
  assert.match(await page.textContent('#other-trajectory'), /ROS trajectory message \(5 points/);

  // the first message, through the waypoint spline
  await page.selectOption('#recording-message', '0');
  await page.selectOption('#recording-interpolation', 'spline');
  ({ request, error } = await analyse(page));
  assert.equal(error, null);
  assert.deepEqual(request.trajectory, { type: 'joint_trajectory', message: requestMessage(PLANS[0]), interpolation: 'spline', samples: 201 });
  api = await postEnergy(live.server, request);
  assert.deepEqual(await plottedRows(page, 'motion-q', 1, 5), apiRows(api.body));
  const mid = api.body.time.findIndex((x) => Math.abs(x - 1) < 1e-9);
  TRAJECTORY_NAMES.forEach((n, k) => assert.ok(Math.abs(api.body.q[mid][JOINTS.indexOf(n)] - PLANS[0].points[2].positions[k]) < 1e-9));
  assert.equal(await page.evaluate(() => window.appell.state.ghost?.request?.trajectory?.message?.points?.length), 5, 'the previous plan is the ghost');

  // the DisplayTrajectory: its first trajectory, from trajectory_start (joint_1, joint_2; the others 0) at t = 0
  await pick(page, '/display_planned_path');
  await page.selectOption('#recording-interpolation', 'controller');
  ({ request, error } = await analyse(page));
  assert.equal(error, null);
  const jt = DISPLAY.trajectory[0].joint_trajectory;
  assert.deepEqual(request.trajectory, {
    type: 'joint_trajectory',
    message: {
      model_id: 'fanuc_lrmate200ic5h',
      trajectory: [{ joint_trajectory: requestMessage(jt) }],
      trajectory_start: { joint_state: { name: ['joint_2', 'joint_1'], position: [0.05, -0.05] } },
    },
    samples: 201,
  });
  api = await postEnergy(live.server, request);
  assert.equal(api.status, 200, JSON.stringify(api.body.error));
  assert.deepEqual(await plottedRows(page, 'motion-q', 1, 5), apiRows(api.body));
  assert.deepEqual(Array.from(api.body.q[0]), [-0.05, 0.05, 0, 0, 0]);
  const end = api.body.time.findIndex((x) => Math.abs(x - 1.25) < 1e-9);
  assert.ok(end >= 0);
  jt.points[2].positions.forEach((v, j) => assert.ok(Math.abs(api.body.q[end][j] - v) < 1e-12));
  assert.equal(await page.evaluate(() => document.querySelector('#optimize').dataset.unavailable), 'true');
  assert.deepEqual(problems, []);
  await page.close();
});

test('dropped on the page: an lz4 recording is read, a .mcap dropped on the 3D view is a recording too, a model without the joints offers one that has them, and an unknown compression is named', async () => {
  const { page, problems } = await startPage();
  await drop(page, '#plots', [{ name: 'arm-lz4.mcap', buffer: await recording({ compression: 'lz4' }) }]);
  const info = await recordingRead(page, 'arm-lz4.mcap');
  assert.equal(info.error, '');
  assert.ok(info.compressions.lz4 > 1, JSON.stringify(info.compressions));
  await pick(page, '/joint_states');
  const { request, error } = await analyse(page);
  assert.equal(error, null);
  assert.equal(request.trajectory.joint_states.length, STATES);
  assert.deepEqual(request.trajectory.joint_states[47].header.stamp, stampOf(nsAt(0.47)));

  // another model: the names are not its joints; the page offers the one that has them
  await page.selectOption('#model-select', 'planar_2r');
  await idle(page);
  await page.waitForSelector('#recording-joints [data-use-model="fanuc_lrmate200ic5h"]');
  assert.match(await page.textContent('#recording-joints'), /none are joints of Planar 2R/);
  await page.click('#recording-joints [data-use-model]');
  await page.waitForFunction(() => window.appell.state.modelId === 'fanuc_lrmate200ic5h' && /all 5 are/.test(window.appell.recording().joints));
  const again = await analyse(page);
  assert.equal(again.error, null);
  assert.equal(again.request.model, 'fanuc_lrmate200ic5h');

  // a .mcap on the 3D view goes to the recording importer, not to the URDF opener
  await drop(page, '#viewer', [{ name: 'odd.mcap', buffer: await recording({ compression: 'bz2' }) }]);
  const odd = await page.waitForFunction(() => {
    const r = window.appell.recording();
    return r.name === 'odd.mcap' && r.error && r;
  }).then((h) => h.jsonValue());
  assert.match(odd.error, /compressed with "bz2"/);
  assert.match(odd.error, /zstd and lz4/);
  assert.ok(await page.isDisabled('#recording-analyse'));
  assert.equal(await page.evaluate(() => window.appell.state.modelId), 'fanuc_lrmate200ic5h', 'no robot was opened');

  // no statistics in the summary: the motion topics' messages counted, the others unknown
  await page.setInputFiles('#recording-file', { name: 'nostats.mcap', mimeType: 'application/octet-stream', buffer: await recording({ statistics: false }) });
  const nostats = await recordingRead(page, 'nostats.mcap');
  assert.equal(nostats.error, '');
  assert.deepEqual(nostats.topics.map((t) => t.count), [2, 1, STATES + 10, null]);
  // a recording cut short (no summary, no footer): read from the start, up to where it ends
  const whole = await recording({ compression: 'zstd' });
  await page.setInputFiles('#recording-file', { name: 'cut.mcap', mimeType: 'application/octet-stream', buffer: whole.subarray(0, Math.floor(whole.length * 0.6)) });
  const cut = await recordingRead(page, 'cut.mcap');
  assert.equal(cut.error, '');
  assert.match(await page.textContent('#recording-info'), /no index \(read whole\) · cut short/);
  const cutStates = cut.topics.find((t) => t.topic === '/joint_states');
  assert.ok(cutStates.count > 20 && cutStates.count < STATES, `${cutStates.count} JointStates before the cut`);
  await pick(page, '/joint_states');
  const partial = await analyse(page);
  assert.equal(partial.error, null);
  assert.ok(partial.request.trajectory.joint_states.length < STATES);

  // not MCAP at all
  await page.setInputFiles('#recording-file', { name: 'notes.mcap', mimeType: 'application/octet-stream', buffer: Buffer.from('not a recording') });
  const bad = await page.waitForFunction(() => /not an MCAP file/.test(window.appell.recording().error) && window.appell.recording()).then((h) => h.jsonValue());
  assert.equal(bad.name, null);
  assert.deepEqual(problems, []);
  await page.close();
});

// A small bag written as rosbag2 does, with `channels` [{topic, type, messages: [{logTime, message}]}]
// (a channel may have none: a topic registered by `ros2 bag record -a` that never published);
// `schemaOf(type)` the schema text stored. Without chunk indexes the page reads it whole.
async function smallBag(channels, { chunkIndex = true, compression = 'none', schemaOf = schemaText } = {}) {
  const buffer = new TempBuffer();
  const writer = new McapWriter({ writable: buffer, chunkSize: 4096, compressChunk: COMPRESS[compression], useChunkIndex: chunkIndex,
                                  useSummaryOffsets: chunkIndex, useStatistics: true });
  await writer.start({ profile: 'ros2', library: 'appell test (rosbag2 layout)' });
  const messages = [];
  for (const c of channels) {
    const [pkg, name] = c.type.split('/');
    const text = schemaOf(c.type);
    const schemaId = await writer.registerSchema({ name: `${pkg}/msg/${name}`, encoding: 'ros2msg', data: new TextEncoder().encode(text) });
    const id = await writer.registerChannel({ topic: c.topic, schemaId, messageEncoding: 'cdr', metadata: new Map() });
    const cdr = new MessageWriter(parse(schemaText(c.type), { ros2: true }));
    for (const m of c.messages) messages.push({ channelId: id, logTime: m.logTime, publishTime: m.logTime, data: cdr.writeMessage(m.message) });
  }
  messages.sort((a, b) => (a.logTime < b.logTime ? -1 : a.logTime > b.logTime ? 1 : 0));
  let sequence = 0;
  for (const m of messages) await writer.addMessage({ ...m, sequence: sequence++ });
  await writer.end();
  return Buffer.from(buffer.get());
}

// JointStates of the FANUC at 100 Hz: logged on the wall clock; stamped by `stampAt(i, logNs)`.
function jointStates(count, stampAt) {
  return Array.from({ length: count }, (_, i) => {
    const t = i / 100, logNs = nsAt(t);
    return { logTime: logNs, message: { header: { stamp: stampAt(i, logNs), frame_id: '' }, name: JOINTS, position: JOINTS.map((_, j) => q(j, t)), velocity: [], effort: [] } };
  });
}

test('bags as recorders leave them: a topic without messages counted 0 and not picked, sim-time stamps with unstamped first messages, a damaged chunk, an empty schema, the previous topic\'s line gone', async () => {
  const { page, problems } = await startPage();
  // MoveIt running, no plan made: its topics registered without messages
  const idleMoveIt = await smallBag([
    { topic: '/display_planned_path', type: 'moveit_msgs/DisplayTrajectory', messages: [] },
    { topic: '/arm_controller/joint_trajectory', type: 'trajectory_msgs/JointTrajectory', messages: [] },
    { topic: '/joint_states', type: 'sensor_msgs/JointState', messages: jointStates(50, (i, ns) => stampOf(ns)) },
  ]);
  await page.setInputFiles('#recording-file', { name: 'idle.mcap', mimeType: 'application/octet-stream', buffer: idleMoveIt });
  const idleRead = await recordingRead(page, 'idle.mcap');
  assert.equal(idleRead.error, '');
  assert.equal(idleRead.topic, '/joint_states');
  assert.deepEqual(idleRead.topics.map((t) => [t.topic, t.count]), [['/arm_controller/joint_trajectory', 0], ['/display_planned_path', 0], ['/joint_states', 50]]);
  assert.match(await page.textContent('#recording-topic-info'), /50 messages over/);

  // sim time: the first 3 messages stamped 0 (before /clock), the others on the simulation's clock
  const simTime = await smallBag([{ topic: '/joint_states', type: 'sensor_msgs/JointState',
    messages: jointStates(60, (i) => (i < 3 ? { sec: 0, nanosec: 0 } : { sec: 0, nanosec: i * 10000000 })) }]);
  await page.setInputFiles('#recording-file', { name: 'sim.mcap', mimeType: 'application/octet-stream', buffer: simTime });
  assert.equal((await recordingRead(page, 'sim.mcap')).error, '');
  const { request, error } = await analyse(page);
  assert.equal(error, null);
  const states = request.trajectory.joint_states;
  assert.equal(states.length, 57);
  assert.deepEqual(states[0].header.stamp, { sec: 0, nanosec: 30000000 });
  assert.match(await page.textContent('#recording-notes'), /3 messages stamped 0 among stamps on another clock than the log's \(sim time\): left out/);

  // a chunk damaged in a bag without an index (read whole): said, not read as a bag cut short
  const whole = await smallBag([{ topic: '/joint_states', type: 'sensor_msgs/JointState', messages: jointStates(300, (i, ns) => stampOf(ns)) }],
                               { chunkIndex: false });
  const damaged = Buffer.from(whole);
  for (let k = 0; k < 16; ++k) damaged[Math.floor(whole.length * 0.4) + k] ^= 0xff;
  await page.setInputFiles('#recording-file', { name: 'damaged.mcap', mimeType: 'application/octet-stream', buffer: damaged });
  const broken = await page.waitForFunction(() => /damaged\.mcap/.test(window.appell.recording().error) && window.appell.recording()).then((h) => h.jsonValue());
  assert.match(broken.error, /^damaged\.mcap is damaged after its first \d+ messages: Incorrect chunk CRC/);
  assert.equal(await page.textContent('#recording-topic-info'), '', 'the previous topic\'s line is gone');
  assert.ok(await page.isDisabled('#recording-analyse'));

  // a schema left empty: the topic cannot be decoded, and says why
  const empty = await smallBag([{ topic: '/joint_states', type: 'sensor_msgs/JointState', messages: jointStates(20, (i, ns) => stampOf(ns)) }],
                               { schemaOf: () => '' });
  await page.setInputFiles('#recording-file', { name: 'empty.mcap', mimeType: 'application/octet-stream', buffer: empty });
  const emptyRead = await recordingRead(page, 'empty.mcap');
  assert.match(emptyRead.error, /its schema \(sensor_msgs\/msg\/JointState\) is empty/);
  assert.ok(await page.isDisabled('#recording-analyse'));
  assert.deepEqual(problems, []);
  await page.close();
});

// A dropped robot's URDF goes in the request too: the JointStates sent leave room for it (a
// 700 kB URDF beside 2 MiB of them was a 413).
test('a JointState topic thinned for the body leaves room for a dropped robot\'s URDF', async () => {
  const { page, problems } = await startPage();
  const bag = await smallBag([{ topic: '/joint_states', type: 'sensor_msgs/JointState', messages: jointStates(30000, (i, ns) => stampOf(ns)) }]);
  await page.setInputFiles('#recording-file', { name: 'long.mcap', mimeType: 'application/octet-stream', buffer: bag });
  assert.equal((await recordingRead(page, 'long.mcap')).error, '');
  // the robot shown as if dropped: its URDF text goes with the request
  await page.evaluate(() => { window.appell.state.dropped = { id: window.appell.state.modelId, urdf: 'x'.repeat(700000) }; });
  let sent = 0;
  await page.route('**/api/v1/energy', (route) => {
    sent = route.request().postDataBuffer().length;
    return route.fulfill({ status: 422, contentType: 'application/json', body: JSON.stringify({ error: { code: 'invalid_urdf', message: 'not a robot', field: '/urdf' } }) });
  });
  await page.click('#recording-analyse');
  await page.waitForFunction(() => window.appell.state.error && !window.appell.state.busy);
  assert.ok(sent > 1e6 && sent <= 2 * 1024 * 1024, `${sent} bytes sent`);
  assert.match(await page.textContent('#recording-notes'), /stamps sent \(the server takes requests up to 2 MiB\)/);
  await page.close();
  assert.ok(problems.every((p) => /422/.test(p)), problems.join('\n'));
});
