// Forward kinematics in the browser, from the server's model document
// (GET /api/v1/models/{id}): every joint's axis and origin are given in the base frame at
// q = 0, so a link's pose is the product of exponentials
//
//     T_link(q) = exp(ξ_1 q_1) · … · exp(ξ_k q_k) · T_link(0)
//
// over the joints from the base to the link, with T_link(0) the joint's origin (the moving
// body's frame at q = 0). Links attached by fixed joints carry a placement in the frame of
// the body that moves them (in the base frame when nothing moves them).
import * as THREE from 'three';

// URDF's convention: R = Rz(yaw) · Ry(pitch) · Rx(roll).
export function poseMatrix(pose) {
  const m = new THREE.Matrix4();
  if (!pose) return m;
  const [r, p, y] = pose.rpy ?? [0, 0, 0];
  m.makeRotationFromEuler(new THREE.Euler(r, p, y, 'ZYX'));
  const [x, yy, z] = pose.xyz ?? [0, 0, 0];
  m.setPosition(x, yy, z);
  return m;
}

// Names of a tool's frame as descriptions write them, as words between _, - or . (or at the ends).
const TOOL_NAME = /(^|[_.-])(tool0?|tcp|ee|eef|end_effector|endeffector|flange|hand|gripper)([_.-]|$)/i;
// …but not a gripper's parts (Fetch's l_gripper_finger_link, PR2's r_gripper_l_finger_tip_link)
const GRIPPER_PART = /finger|knuckle|jaw|pad|(^|[_.-])tip([_.-]|$)/i;

const scratchPoint = new THREE.Vector3();
const scratchMotion = new THREE.Matrix4();

export class Kinematics {
  constructor(model) {
    this.model = model;
    // The coordinates q are model.joints; each joint of model.mimic moves by
    // multiplier · q[its leader] + offset.
    this.dof = model.joints.length;
    const coordinateOf = new Map(model.joints.map((j, c) => [j.name, c]));
    const described = [
      ...model.joints.map((j) => ({ ...j, leader: j.name, multiplier: 1, offset: 0 })),
      ...(model.mimic ?? []),
    ];
    this.joints = described.map((j, index) => {
      const axis = new THREE.Vector3(...j.axis).normalize();
      const origin = poseMatrix(j.origin);
      return {
        index,
        name: j.name,
        type: j.type,
        link: j.link,
        parentLink: j.parent_link,
        limits: j.limits,
        coordinate: coordinateOf.get(j.leader),
        multiplier: j.multiplier,
        offset: j.offset,
        axis,
        point: new THREE.Vector3().setFromMatrixPosition(origin),
        origin,
      };
    });
    this.jointByName = new Map(this.joints.map((j) => [j.name, j]));
    this.jointByLink = new Map(this.joints.map((j) => [j.link, j]));
    // Each joint's chain of joints from the base, itself last.
    for (const j of this.joints) {
      const chain = [];
      let cur = j;
      const seen = new Set();
      while (cur && !seen.has(cur)) {
        seen.add(cur);
        chain.unshift(cur);
        cur = cur.parentLink ? this.jointByLink.get(cur.parentLink) : null;
      }
      j.chain = chain;
    }
    this.links = model.links.map((l) => ({
      name: l.name,
      movedBy: l.moved_by ? this.jointByName.get(l.moved_by) : null,
      placement: poseMatrix(l.placement),
    }));
    this.linkByName = new Map(this.links.map((l) => [l.name, l]));
  }

  // exp(ξ q) of one joint, in the base frame.
  static jointMotion(joint, q, out = new THREE.Matrix4()) {
    if (joint.type === 'prismatic') {
      out.makeTranslation(joint.axis.x * q, joint.axis.y * q, joint.axis.z * q);
      return out;
    }
    // Rotation by q about the line through `point` along `axis`: t = p − R p.
    out.makeRotationAxis(joint.axis, q);
    const p = joint.point;
    const rp = scratchPoint.copy(p).applyMatrix4(out);
    out.setPosition(p.x - rp.x, p.y - rp.y, p.z - rp.z);
    return out;
  }

  // The motion of joint j at coordinates q (a mimic joint's from its leader's).
  static motionAt(j, q, out) {
    return Kinematics.jointMotion(j, j.multiplier * (q[j.coordinate] ?? 0) + j.offset, out);
  }

  // Body poses (one per joint, mimic joints' too, in the base frame) at coordinates q.
  bodyPoses(q) {
    const motions = this.joints.map((j) => Kinematics.motionAt(j, q));
    return this.joints.map((j) => {
      const m = new THREE.Matrix4();
      for (const c of j.chain) m.multiply(motions[c.index]);
      return m.multiply(j.origin);
    });
  }

  // Every link frame's pose in the base frame: Map(link name → Matrix4).
  linkPoses(q) {
    const bodies = this.bodyPoses(q);
    const out = new Map();
    for (const l of this.links) {
      const base = l.movedBy ? bodies[l.movedBy.index].clone() : new THREE.Matrix4();
      out.set(l.name, base.multiply(l.placement));
    }
    return out;
  }

  // The link the page traces as the tool path: of the links named as a tool, a flange, a hand
  // or a gripper is (tool0, panda_hand_tcp, ee_link, end_effector, flange, …) and not as a
  // gripper's part, the one with the most joints before it (the last in the file of those),
  // else the file's last link. A hand's fingers come after it in many files (Panda's).
  toolLink() {
    const depth = (l) => (l.movedBy ? l.movedBy.chain.length : 0);
    let tool = null;
    for (const l of this.links)
      if (TOOL_NAME.test(l.name) && !GRIPPER_PART.test(l.name) && (!tool || depth(l) >= depth(tool))) tool = l;
    return (tool ?? this.links[this.links.length - 1]).name;
  }

  // One link frame's pose at coordinates q (linkPoses(q).get(name), without the other links'
  // and without allocating: for a path of many samples), into `out`.
  linkPose(name, q, out = new THREE.Matrix4()) {
    const l = this.linkByName.get(name);
    out.identity();
    if (l.movedBy) {
      for (const c of l.movedBy.chain) out.multiply(Kinematics.motionAt(c, q, scratchMotion));
      out.multiply(l.movedBy.origin);
    }
    return out.multiply(l.placement);
  }

  // The joint value that takes link pose `parent0 → child0` (at q = 0) to `parent → child`:
  // reads the angle (or travel) back from posed frames, e.g. from the scene.
  static jointValueFromPoses(joint, parent0, child0, parent, child) {
    const rel0 = parent0.clone().invert().multiply(child0);
    const rel = parent.clone().invert().multiply(child);
    const delta = rel0.clone().invert().multiply(rel); // motion in the child's frame at q = 0
    // The axis in the child's frame at q = 0.
    const r0 = new THREE.Matrix4().extractRotation(child0);
    const axisLocal = joint.axis.clone().applyMatrix4(r0.clone().transpose()).normalize();
    if (joint.type === 'prismatic') {
      return new THREE.Vector3().setFromMatrixPosition(delta).dot(axisLocal);
    }
    const qn = new THREE.Quaternion().setFromRotationMatrix(delta);
    const v = new THREE.Vector3(qn.x, qn.y, qn.z);
    return 2 * Math.atan2(v.dot(axisLocal), qn.w);
  }
}
