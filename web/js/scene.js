// The 3D view: the arm from the server's GLB meshes, posed by forward kinematics.
// URDF is Z-up; three.js is Y-up: everything robot-related hangs under `root`, which is
// rotated −90° about x, so the base frame's z points up on screen.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { STLLoader } from 'three/addons/loaders/STLLoader.js';
import { ColladaLoader } from 'three/addons/loaders/ColladaLoader.js';
import { OBJLoader } from 'three/addons/loaders/OBJLoader.js';
import { Kinematics, poseMatrix } from './kinematics.js';

const DEG = Math.PI / 180;

// The default camera, in the base frame: azimuth about z from +x toward +y, elevation above
// the xy plane; distance and target frame the arm at q = 0.
export const DEFAULT_VIEW = { azimuth: -68, elevation: 14, fovy: 35 };

// base frame (z up) -> three world (y up)
const zUpToYUp = (v) => new THREE.Vector3(v.x, v.z, -v.y);
const yUpToZUp = (v) => new THREE.Vector3(v.x, -v.z, v.y);

const GREY = [0.7, 0.7, 0.7, 1];

function standardMaterial(rgba) {
  return new THREE.MeshStandardMaterial({
    color: new THREE.Color().setRGB(rgba[0], rgba[1], rgba[2], THREE.SRGBColorSpace),
    roughness: 0.42,
    metalness: 0.08,
    transparent: rgba[3] < 1,
    opacity: rgba[3],
  });
}

// An STL file's contents for three's reader: an ASCII one from its "solid" on, in lower case, as
// the server reads it (three's reader takes a file for ASCII only when "solid" is in its first
// bytes, and reads lower-case keywords only: files in capitals, "SOLID … FACET NORMAL", as some
// CAD exporters write them, were read as binary). A binary STL is 84 + 50·n bytes, n its count
// at byte 80, whatever its header says.
async function stlData(file) {
  const bytes = new Uint8Array(await file.arrayBuffer());
  const binary = bytes.length >= 84 && 84 + 50 * new DataView(bytes.buffer).getUint32(80, true) === bytes.length;
  if (binary) return bytes.buffer;
  const text = new TextDecoder().decode(bytes).trimStart().toLowerCase();
  return text.startsWith('solid') ? text : bytes.buffer;
}

// The given file a mesh URI names: the one whose path ends in most of the URI's path
// (package://NAME/meshes/a.dae matches …/NAME/meshes/a.dae, then meshes/a.dae, then a.dae).
// Names that differ in case only (part.STL for part.stl, as Windows tools write them) match
// when no name matches exactly.
export function fileForUri(files, uri) {
  const want = uri.replace(/^(package|file):\/\//, '').replace(/^\$\(find ([^)]+)\)/, '$1').split('/').filter(Boolean);
  const bestBy = (same) => {
    let best = null, bestLength = 0;
    for (const f of files) {
      const have = f.path.split('/');
      let k = 0;
      while (k < want.length && k < have.length && same(have[have.length - 1 - k], want[want.length - 1 - k])) k++;
      if (k > bestLength) [best, bestLength] = [f, k];
    }
    return best;
  };
  return bestBy((a, b) => a === b) ?? bestBy((a, b) => a.toLowerCase() === b.toLowerCase());
}

export class ArmView {
  constructor(container) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.outputColorSpace = THREE.SRGBColorSpace;
    this.renderer.toneMapping = THREE.NoToneMapping;
    this.renderer.shadowMap.enabled = true;
    this.renderer.shadowMap.type = THREE.PCFShadowMap;
    this.renderer.domElement.className = 'arm-canvas';
    container.prepend(this.renderer.domElement);

    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xdde3ea);

    this.camera = new THREE.PerspectiveCamera(DEFAULT_VIEW.fovy, 1, 0.02, 50);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = false;
    this.controls.addEventListener('change', () => this.requestRender());

    // Lights: a sky/ground ambient, a key light with soft shadows, a cool fill from the side.
    this.scene.add(new THREE.HemisphereLight(0xf2f5fa, 0x4a525c, 1.05));
    this.key = new THREE.DirectionalLight(0xfff8ee, 2.9);
    this.key.castShadow = true;
    this.key.shadow.mapSize.set(1024, 1024);
    this.key.shadow.bias = -0.001;
    this.key.shadow.normalBias = 0.02;
    this.scene.add(this.key, this.key.target);
    this.fill = new THREE.DirectionalLight(0xd6e2ff, 0.8);
    this.scene.add(this.fill);

    this.root = new THREE.Group();
    this.root.rotation.x = -Math.PI / 2;
    this.scene.add(this.root);

    this.ground = new THREE.Group();
    this.scene.add(this.ground);

    this.links = new Map(); // link name -> Group (matrix = link pose in the base frame)
    this.frameHelpers = [];
    this.showFrames = false;
    this.showPath = true;
    this.loader = new GLTFLoader();
    this.q = [];
    this.raf = null; // the frame that renders what changed

    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
  }

  // Renders at the next frame, once however many changes come before it (no frames asked for
  // while nothing changes: each one costs the page a frame, composited in software headless).
  requestRender() {
    this.raf ??= requestAnimationFrame(() => this.renderNow());
  }

  renderNow() {
    if (this.raf != null) cancelAnimationFrame(this.raf);
    this.raf = null;
    this.renderer.render(this.scene, this.camera);
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth);
    const h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, true);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  // Builds the arm of a model document; resolves when every mesh is loaded. A robot sent as
  // URDF text (POST /describe) brings its mesh files as `files` ([{file, path}]); where one
  // is missing, or the robot has no visual, its links' inertia boxes and frames are drawn.
  async setModel(model, files = []) {
    this.model = model;
    this.kin = new Kinematics(model);
    for (const g of this.links.values()) this.root.remove(g);
    this.links.clear();
    this.frameHelpers = [];
    this.path?.removeFromParent();
    this.path = null;
    this.pathQs = null;
    this.payloadMarker = null;
    this.sensorMarker = null;

    for (const l of this.kin.links) {
      const g = new THREE.Group();
      g.name = l.name;
      g.matrixAutoUpdate = false;
      const axes = new THREE.AxesHelper(0.09);
      axes.material.depthTest = false;
      axes.material.transparent = true;
      axes.renderOrder = 10;
      axes.visible = this.showFrames;
      g.add(axes);
      this.frameHelpers.push(axes);
      this.root.add(g);
      this.links.set(l.name, g);
    }

    const missing = []; // the visuals whose mesh file was not given
    const loads = model.visuals.map(async (v) => {
      const group = this.links.get(v.link);
      if (!group) return;
      const object = v.mesh ? (await this.loader.loadAsync(v.mesh)).scene : await this.visualObject(v, files);
      if (!object || object.missing) {
        missing.push(object?.missing ?? `${v.geometry?.uri ?? v.name}: not drawn`);
        return;
      }
      const holder = new THREE.Group();
      holder.matrixAutoUpdate = false;
      holder.matrix.copy(poseMatrix(v.origin));
      // the mesh file's own materials where it has them (DAE, glTF), else the URDF's colour, else grey
      const material = object.userData.ownMaterials ? null : standardMaterial(v.rgba ?? GREY);
      object.traverse((o) => {
        if (o.isMesh) {
          if (material) o.material = material;
          o.castShadow = true;
          o.receiveShadow = true;
        }
      });
      holder.add(object);
      group.add(holder);
    });
    await Promise.all(loads);
    this.missingMeshes = missing;
    if (missing.length || !model.visuals.length) this.addInertiaBoxes(model);
    this.setShowFrames(this.showFrames || missing.length > 0 || !model.visuals.length);

    this.pose(new Array(model.joints.length).fill(0));
    this.frameTheArm();
    this.requestRender();
  }

  // Poses every link: T_link(q) by the product of exponentials.
  pose(q) {
    if (!this.kin) return;
    this.q = q.slice();
    const poses = this.kin.linkPoses(q);
    for (const [name, m] of poses) {
      const g = this.links.get(name);
      if (g) {
        g.matrix.copy(m);
        g.matrixWorldNeedsUpdate = true;
      }
    }
    this.requestRender();
  }

  // The joint value the scene shows, read back from the posed link groups.
  jointAngle(name) {
    const joint = this.kin?.jointByName.get(name);
    if (!joint) return null;
    const zero = this.kin.linkPoses(new Array(this.kin.dof).fill(0));
    const child = this.links.get(joint.link);
    const parent = joint.parentLink ? this.links.get(joint.parentLink) : null;
    const I = new THREE.Matrix4();
    const value = Kinematics.jointValueFromPoses(
      joint,
      joint.parentLink ? zero.get(joint.parentLink) : I,
      zero.get(joint.link),
      parent ? parent.matrix : I,
      child.matrix,
    );
    if (joint.type === 'prismatic') return value;
    // a rotation gives the angle modulo 2π: take it in (−π, π], or shifted into the limits
    let a = Math.atan2(Math.sin(value), Math.cos(value));
    const { lower, upper } = joint.limits ?? {};
    if (Number.isFinite(upper) && a > upper) a -= 2 * Math.PI;
    if (Number.isFinite(lower) && a < lower) a += 2 * Math.PI;
    return a;
  }

  // The box the arm fills over poses qs (every few of them), in three's world frame.
  sweptBox(qs) {
    const box = new THREE.Box3();
    const saved = this.q.slice();
    const step = Math.max(1, Math.floor(qs.length / 12));
    for (let i = 0; i < qs.length; i += step) this.addPoseBox(box, qs.at(i));
    this.addPoseBox(box, qs.at(qs.length - 1));
    this.pose(saved);
    this.root.updateMatrixWorld(true);
    return box;
  }

  addPoseBox(box, q) {
    this.pose(q);
    this.root.updateMatrixWorld(true);
    for (const g of this.links.values())
      g.traverse((o) => {
        if (o.isMesh && o.geometry) {
          o.geometry.boundingBox ?? o.geometry.computeBoundingBox();
          box.union(o.geometry.boundingBox.clone().applyMatrix4(o.matrixWorld));
        }
      });
  }

  // Ground grid, the key light's shadow camera and the camera, sized to the arm at q = 0
  // and, when given, along a trajectory (its box). The floor is the base's z = 0, or lower
  // when the arm reaches below it (an arm in a vertical plane).
  frameTheArm(extra = null) {
    const box = this.sweptBox([new Array(this.kin.dof).fill(0)]);
    if (extra && !extra.isEmpty()) box.union(extra);
    if (box.isEmpty()) box.set(new THREE.Vector3(-0.5, 0, -0.5), new THREE.Vector3(0.5, 1, 0.5));
    this.reach = box.getBoundingSphere(new THREE.Sphere());
    const sphere = this.reach;
    // Reach in the horizontal plane: the arm's extent at q = 0 swept about the base.
    const r = Math.max(0.4, Math.hypot(Math.max(Math.abs(box.min.x), Math.abs(box.max.x)), Math.max(Math.abs(box.min.z), Math.abs(box.max.z))), box.max.y - box.min.y);
    const size = Math.ceil((2.2 * r) / 0.25) * 0.25;

    this.ground.clear();
    this.ground.position.y = box.min.y < -0.01 ? box.min.y - 0.02 : 0;
    const grid = new THREE.GridHelper(size, Math.round(size / 0.05), 0xc3cad3, 0xd9dee5);
    const major = new THREE.GridHelper(size, Math.round(size / 0.25), 0x9aa4b0, 0x9aa4b0);
    major.position.y = 0.0005;
    const shadowPlane = new THREE.Mesh(new THREE.PlaneGeometry(size * 2, size * 2), new THREE.ShadowMaterial({ opacity: 0.2 }));
    shadowPlane.rotation.x = -Math.PI / 2;
    shadowPlane.position.y = -0.0005;
    shadowPlane.receiveShadow = true;
    // The base frame's axes on the floor (x red, y green, z blue), converted to y-up.
    const axes = new THREE.AxesHelper(0.15);
    axes.position.y = 0.001;
    axes.rotation.x = -Math.PI / 2;
    this.ground.add(shadowPlane, grid, major, axes);

    const extent = Math.max(size * 0.75, 0.6);
    const c = new THREE.Vector3(0, Math.max(sphere.center.y, this.ground.position.y + 0.3), 0);
    // from the front right, high: shading on the arm, its shadow on the floor behind it
    this.key.position.set(c.x + 1.2, c.y + 2.2, c.z + 2.3);
    this.key.target.position.copy(c);
    const cam = this.key.shadow.camera;
    cam.left = -extent; cam.right = extent; cam.top = extent; cam.bottom = -extent;
    cam.near = 0.1; cam.far = 10;
    cam.updateProjectionMatrix();
    this.fill.position.set(c.x - 2, c.y + 0.8, c.z - 1.2);
    this.frameBox(box);
  }

  // Points the camera, from DEFAULT_VIEW's direction, at a box (three's world frame) so
  // that it fills the view. Without a box: the arm at q = 0 or along the last trajectory.
  frameBox(box) {
    if (box.isEmpty()) return;
    const center = box.getCenter(new THREE.Vector3());
    const az = DEFAULT_VIEW.azimuth * DEG, el = DEFAULT_VIEW.elevation * DEG;
    const back = zUpToYUp(new THREE.Vector3(Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el))).normalize();
    const right = new THREE.Vector3(0, 1, 0).cross(back).normalize();
    const up = back.clone().cross(right);
    const tanV = Math.tan((DEFAULT_VIEW.fovy * DEG) / 2);
    const tanH = tanV * Math.max(0.3, this.camera.aspect || 1);
    // the nearest distance from which every corner of the box is inside the view, with a margin
    let distance = 0;
    for (let i = 0; i < 8; i++) {
      const p = new THREE.Vector3(i & 1 ? box.max.x : box.min.x, i & 2 ? box.max.y : box.min.y, i & 4 ? box.max.z : box.min.z).sub(center);
      const z = p.dot(back);
      distance = Math.max(distance, z + Math.abs(p.dot(right)) / (tanH * 0.9), z + Math.abs(p.dot(up)) / (tanV * 0.9));
    }
    this.setView({
      azimuth: DEFAULT_VIEW.azimuth,
      elevation: DEFAULT_VIEW.elevation,
      distance,
      target: [center.x, -center.z, center.y],
    });
  }

  resetView() {
    this.frameTheArm(this.pathQs?.length ? this.sweptBox(this.pathQs) : null);
  }

  // Camera in the base frame: { azimuth, elevation (deg), distance (m), target [x, y, z] (m) }.
  setView({ azimuth, elevation, distance, target }) {
    const t = zUpToYUp(new THREE.Vector3(...target));
    const az = azimuth * DEG, el = elevation * DEG;
    const dir = new THREE.Vector3(Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el));
    this.camera.position.copy(t).add(zUpToYUp(dir).multiplyScalar(distance));
    this.controls.target.copy(t);
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.requestRender();
  }

  view() {
    const t = yUpToZUp(this.controls.target);
    const d = yUpToZUp(this.camera.position.clone().sub(this.controls.target));
    const distance = d.length();
    return {
      azimuth: Math.atan2(d.y, d.x) / DEG,
      elevation: Math.asin(d.z / distance) / DEG,
      distance,
      target: [t.x, t.y, t.z],
      fovy: this.camera.fov,
    };
  }

  // The three.js object of a visual given as geometry (a robot sent as URDF text): a URDF
  // primitive, or a mesh file of `files` read by three's own loaders; null if the file is not
  // there. userData.ownMaterials: the file's materials colour it (DAE, glTF), as on the server.
  async visualObject(v, files) {
    const g = v.geometry ?? {};
    let geometry = null;
    if (g.type === 'box') geometry = new THREE.BoxGeometry(...g.size);
    if (g.type === 'sphere') geometry = new THREE.SphereGeometry(g.radius, 32, 16);
    if (g.type === 'cylinder') geometry = new THREE.CylinderGeometry(g.radius, g.radius, g.length, 48).rotateX(Math.PI / 2); // URDF: along z
    if (geometry) return new THREE.Mesh(geometry);
    if (g.type !== 'mesh') return null;
    const found = fileForUri(files, g.uri);
    if (!found) return { missing: `${g.uri}: no such file given` };
    const url = URL.createObjectURL(found.file);
    const extension = found.path.toLowerCase().split('.').pop();
    try {
      let object;
      if (extension === 'stl') {
        // the facets' normals from their corners, as the server takes them: files that leave them 0 0 0 drew black
        const facets = new STLLoader().parse(await stlData(found.file));
        facets.deleteAttribute('normal');
        facets.computeVertexNormals();
        object = new THREE.Mesh(facets);
      } else if (extension === 'dae') {
        object = (await new ColladaLoader().loadAsync(url)).scene;
        object.quaternion.identity(); // coordinates as authored, as the server reads them (its <up_axis> ignored)
        object.userData.ownMaterials = true;
      } else if (extension === 'obj') {
        object = await new OBJLoader().loadAsync(url);
      } else if (extension === 'gltf' || extension === 'glb') {
        object = (await this.loader.loadAsync(url)).scene;
        object.userData.ownMaterials = true;
      } else {
        return { missing: `${found.path}: .${extension} is not a mesh format the page reads (STL, DAE, OBJ, glTF)` };
      }
      const holder = new THREE.Group();
      holder.scale.set(...(g.scale ?? [1, 1, 1]));
      holder.add(object);
      holder.userData.ownMaterials = object.userData.ownMaterials;
      return holder;
    } catch {
      return { missing: `${found.path}: not a readable ${extension.toUpperCase()} file` };
    } finally {
      URL.revokeObjectURL(url);
    }
  }

  // A translucent box per link with mass, of the uniform box's size with that link's
  // principal moments about its axes (s_x = √(6 (I_yy + I_zz − I_xx) / m), …), at its centre of mass.
  addInertiaBoxes(model) {
    const material = new THREE.MeshStandardMaterial({ color: 0x6f8fb8, transparent: true, opacity: 0.45, roughness: 0.6 });
    for (const l of model.links) {
      const group = this.links.get(l.name);
      if (!group || !(l.mass > 0) || !l.inertia) continue;
      const { ixx, iyy, izz } = l.inertia;
      const side = (a, b, c) => Math.max(0.01, Math.sqrt(Math.max(0, (6 * (b + c - a)) / l.mass)));
      const box = new THREE.Mesh(new THREE.BoxGeometry(side(ixx, iyy, izz), side(iyy, ixx, izz), side(izz, ixx, iyy)), material);
      box.position.set(...l.com);
      box.castShadow = true;
      box.name = `inertia:${l.name}`;
      group.add(box);
    }
  }

  setShowFrames(on) {
    this.showFrames = on;
    for (const a of this.frameHelpers) a.visible = on;
    this.requestRender();
  }

  setShowPath(on) {
    this.showPath = on;
    if (this.path) this.path.visible = on;
    this.requestRender();
  }

  // The path of the tool link's origin (Kinematics.toolLink) along the computed trajectory; qs: the samples' joint
  // values, { length, at(i) } (an Array, or series.js samplesOf()).
  setPath(qs) {
    this.pathQs = qs ?? null;
    this.path?.removeFromParent();
    this.path = null;
    if (!qs?.length || !this.kin) return;
    const tip = this.kin.toolLink();
    const pose = new THREE.Matrix4();
    const points = new Float32Array(3 * qs.length);
    for (let i = 0; i < qs.length; i++) {
      const e = this.kin.linkPose(tip, qs.at(i), pose).elements; // column-major: the position is 12..14
      points[3 * i] = e[12];
      points[3 * i + 1] = e[13];
      points[3 * i + 2] = e[14];
    }
    const geom = new THREE.BufferGeometry().setAttribute('position', new THREE.BufferAttribute(points, 3));
    this.path = new THREE.Line(geom, new THREE.LineBasicMaterial({ color: 0x1f6fd1, transparent: true, opacity: 0.85 }));
    this.path.visible = this.showPath;
    this.root.add(this.path);
    this.requestRender();
  }

  // A payload: a sphere at its centre of mass, sized by its mass (steel density).
  setPayload(payload) {
    this.payloadMarker?.removeFromParent();
    this.payloadMarker = null;
    if (!payload || !this.links.has(payload.link)) return this.requestRender();
    const radius = Math.min(0.032, Math.max(0.015, 0.7 * Math.cbrt((3 * payload.mass) / (4 * Math.PI * 7850))));
    const m = new THREE.Mesh(
      new THREE.SphereGeometry(radius, 32, 16),
      new THREE.MeshStandardMaterial({ color: 0x8e44ad, roughness: 0.35, metalness: 0.2 }),
    );
    m.castShadow = true;
    m.position.set(...(payload.com ?? [0, 0, 0]));
    m.name = 'payload';
    this.links.get(payload.link).add(m);
    this.payloadMarker = m;
    this.requestRender();
  }

  // An accelerometer: an orange cube at its point, with an arrow along its axis.
  setSensor(sensor) {
    this.sensorMarker?.removeFromParent();
    this.sensorMarker = null;
    if (!sensor || !this.links.has(sensor.link)) return this.requestRender();
    const g = new THREE.Group();
    g.name = 'sensor';
    const box = new THREE.Mesh(
      new THREE.BoxGeometry(0.03, 0.03, 0.03),
      new THREE.MeshStandardMaterial({ color: 0xf39c12, roughness: 0.4 }),
    );
    box.castShadow = true;
    g.add(box);
    const axis = new THREE.Vector3(...(sensor.axis ?? [0, 0, 1]));
    if (axis.lengthSq() > 0) {
      const arrow = new THREE.ArrowHelper(axis.normalize(), new THREE.Vector3(), 0.12, 0xe67e22, 0.035, 0.02);
      g.add(arrow);
    }
    g.position.set(...(sensor.point ?? [0, 0, 0]));
    this.links.get(sensor.link).add(g);
    this.sensorMarker = g;
    this.requestRender();
  }

  // Screen-space position (CSS px within the canvas) of a link's origin: used for labels.
  project(link) {
    const g = this.links.get(link);
    if (!g) return null;
    const p = new THREE.Vector3().setFromMatrixPosition(g.matrixWorld).project(this.camera);
    return { x: ((p.x + 1) / 2) * this.container.clientWidth, y: ((1 - p.y) / 2) * this.container.clientHeight };
  }
}
