// The 3D viewer: a floor grid, an orbit camera, the skeleton drawn from the motion JSON's joints
// (docs/formats.md "Motion JSON") and, optionally, the skinned body mesh of the GLB export.
// The motion is Z-up metres; three.js is Y-up: a point (x, y, z) is drawn at (x, z, -y), a
// rotation of -90 degrees about X (the same map the BVH and glTF writers use), so the rest pose's
// facing -y becomes +z, towards the default camera.
import * as THREE from 'three';
import {OrbitControls} from 'three/addons/controls/OrbitControls.js';
import {GLTFLoader} from 'three/addons/loaders/GLTFLoader.js';

const kLeft = new Set([1, 4, 7, 10, 13, 16, 18, 20, 22]);   // SMPL left_* joints
const kRight = new Set([2, 5, 8, 11, 14, 17, 19, 21, 23]);  // SMPL right_* joints
const kColorLeft = new THREE.Color(0x4fa3ff);
const kColorRight = new THREE.Color(0xff6b5b);
const kColorMid = new THREE.Color(0xe8e8e8);

export function zUpToYUp([x, y, z]) {
  return [x, z, -y];
}

// A square floor grid, `size` metres across with `cell` metre cells, at y = 0. Built from one
// segment per cell edge rather than one line per row (as THREE.GridHelper does): long lines that
// pass behind the camera are dropped by some software rasterisers (SwiftShader, which headless
// chromium uses), which left the floor near the camera empty.
function floorGrid(size, cell, color) {
  const n = Math.round(size / cell);
  const h = size / 2;
  const pos = [];
  for (let i = 0; i <= n; i++) {
    const a = -h + i * cell;
    for (let j = 0; j < n; j++) {
      const b0 = -h + j * cell;
      const b1 = b0 + cell;
      pos.push(a, 0, b0, a, 0, b1, b0, 0, a, b1, 0, a);
    }
  }
  const geo = new THREE.BufferGeometry();
  geo.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
  return new THREE.LineSegments(geo, new THREE.LineBasicMaterial({color}));
}

export class Viewer {
  constructor(container) {
    this.container = container;
    // preserveDrawingBuffer: the canvas can be read back (the browser test checks it draws).
    this.renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.canvas = this.renderer.domElement;
    this.canvas.id = 'viewer-canvas';
    this.canvas.setAttribute('role', 'img');
    this.canvas.setAttribute('aria-label', '3D view of the generated motion (drag to orbit, ' +
                                           'scroll to zoom, right-drag to pan)');
    container.appendChild(this.canvas);

    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x262a30);
    // 0.5 m cells, 30 m across; it moves with the body in whole cells (setTime), so the floor
    // never ends under a motion that travels far and the cells stay fixed in the world.
    this.grid = floorGrid(30, 0.5, 0x4a505a);
    this.scene.add(this.grid);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 2.0));
    const sun = new THREE.DirectionalLight(0xffffff, 1.5);
    sun.position.set(3, 6, 4);
    this.scene.add(sun);

    this.camera = new THREE.PerspectiveCamera(40, 1, 0.05, 200);
    this.camera.position.set(2.3, 1.6, 3.3);
    this.controls = new OrbitControls(this.camera, this.canvas);
    this.controls.target.set(0, 0.9, 0);
    this.controls.enableDamping = true;
    this.controls.update();

    this.follow = true;
    this.showSkeleton = true;
    this.motion = null;
    this.frame = 0;
    this.mesh = null;
    this.group = new THREE.Group();
    this.scene.add(this.group);
    // The timeline's root waypoints and the path through them (setWaypoints).
    this.waypointGroup = new THREE.Group();
    this.scene.add(this.waypointGroup);
    this.waypoints = [];

    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
    // Drawn only when something changed (the camera, the frame, the scene): an idle viewer
    // costs nothing, which matters under software WebGL.
    this.dirty = true;
    this.renderer.setAnimationLoop(() => {
      if (this.controls.update() || this.dirty) {
        this.renderer.render(this.scene, this.camera);
        this.dirty = false;
      }
    });
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth);
    const h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, false);
    this.canvas.style.width = '100%';
    this.canvas.style.height = '100%';
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.dirty = true;
  }

  // motion: the parsed motion JSON. Throws on a malformed one (the caller shows the message).
  setMotion(motion) {
    const {joints, parents, fps} = motion;
    if (!Array.isArray(joints) || joints.length === 0 || !Array.isArray(parents)) {
      throw new Error('the motion JSON has no joints');
    }
    this.clearMotion();
    const nJ = parents.length;
    this.fps = fps || 20;
    this.frames = joints.map((f) => f.map(zUpToYUp));  // [T][24][3], Y-up
    this.bones = [];
    for (let j = 0; j < nJ; j++) if (parents[j] >= 0) this.bones.push([parents[j], j]);
    const side = (j) => (kLeft.has(j) ? kColorLeft : kRight.has(j) ? kColorRight : kColorMid);

    const boneGeo = new THREE.CylinderGeometry(1, 1, 1, 8);  // unit height along Y
    const mat = new THREE.MeshStandardMaterial({roughness: 0.6, metalness: 0.0});
    this.boneMesh = new THREE.InstancedMesh(boneGeo, mat, this.bones.length);
    this.bones.forEach(([, j], i) => this.boneMesh.setColorAt(i, side(j)));
    this.jointMesh = new THREE.InstancedMesh(new THREE.SphereGeometry(1, 12, 8), mat, nJ);
    for (let j = 0; j < nJ; j++) this.jointMesh.setColorAt(j, side(j));
    // Thin lines too: the skeleton stays visible however far the camera is.
    const linePos = new Float32Array(this.bones.length * 6);
    const lineGeo = new THREE.BufferGeometry();
    lineGeo.setAttribute('position', new THREE.BufferAttribute(linePos, 3));
    this.lines = new THREE.LineSegments(lineGeo, new THREE.LineBasicMaterial({color: 0xffffff}));
    this.skeleton = new THREE.Group();
    this.skeleton.add(this.boneMesh, this.jointMesh, this.lines);
    this.skeleton.visible = this.showSkeleton;
    this.group.add(this.skeleton);

    // The pelvis path on the floor.
    const path = this.frames.map((f) => new THREE.Vector3(f[0][0], 0.003, f[0][2]));
    this.trail = new THREE.Line(new THREE.BufferGeometry().setFromPoints(path),
                                new THREE.LineBasicMaterial({color: 0xd9b44a}));
    this.group.add(this.trail);

    this.motion = motion;
    this.frame = -1;
    this.lastPelvis = null;
    const p = this.frames[0][0];
    this.controls.target.set(p[0], 0.9, p[2]);
    this.camera.position.set(p[0] + 2.3, 1.6, p[2] + 3.3);
    this.setTime(0);
  }

  clearMotion() {
    this.dirty = true;
    this.group.clear();
    this.motion = null;
    this.frames = null;
    this.setMeshData(null);
  }

  get duration() {
    return this.frames ? (this.frames.length - 1) / this.fps : 0;
  }

  get nFrames() {
    return this.frames ? this.frames.length : 0;
  }

  // t in seconds from the motion's first frame.
  setTime(t) {
    if (!this.frames) return;
    const f = Math.min(this.frames.length - 1, Math.max(0, Math.round(t * this.fps)));
    if (this.mixer) {
      this.mixer.setTime(Math.min(t, this.duration));
      this.dirty = true;
    }
    if (f === this.frame) return;
    this.frame = f;
    this.dirty = true;
    const pts = this.frames[f];
    const m = new THREE.Matrix4();
    const q = new THREE.Quaternion();
    const up = new THREE.Vector3(0, 1, 0);
    const a = new THREE.Vector3();
    const b = new THREE.Vector3();
    const dir = new THREE.Vector3();
    const linePos = this.lines.geometry.attributes.position.array;
    this.bones.forEach(([pj, j], i) => {
      a.fromArray(pts[pj]);
      b.fromArray(pts[j]);
      dir.subVectors(b, a);
      const len = dir.length();
      q.setFromUnitVectors(up, len > 1e-9 ? dir.clone().divideScalar(len) : up);
      m.compose(a.clone().add(b).multiplyScalar(0.5), q, new THREE.Vector3(0.018, len, 0.018));
      this.boneMesh.setMatrixAt(i, m);
      linePos.set(pts[pj], i * 6);
      linePos.set(pts[j], i * 6 + 3);
    });
    for (let j = 0; j < pts.length; j++) {
      const r = j === 15 ? 0.09 : 0.028;  // the head joint gets a head-sized ball
      m.compose(new THREE.Vector3().fromArray(pts[j]), new THREE.Quaternion(),
                new THREE.Vector3(r, r, r));
      this.jointMesh.setMatrixAt(j, m);
    }
    this.boneMesh.instanceMatrix.needsUpdate = true;
    this.jointMesh.instanceMatrix.needsUpdate = true;
    this.lines.geometry.attributes.position.needsUpdate = true;
    this.lines.geometry.computeBoundingSphere();
    this.boneMesh.computeBoundingSphere();
    this.jointMesh.computeBoundingSphere();

    // Follow the pelvis on the floor plane: the camera keeps its offset, the user keeps orbiting.
    const pelvis = new THREE.Vector3(pts[0][0], 0, pts[0][2]);
    this.grid.position.set(Math.round(pelvis.x / 0.5) * 0.5, 0, Math.round(pelvis.z / 0.5) * 0.5);
    if (this.follow && this.lastPelvis) {
      const d = pelvis.clone().sub(this.lastPelvis);
      this.controls.target.add(d);
      this.camera.position.add(d);
    }
    this.lastPelvis = pelvis;
  }

  // The root waypoints [{x, y}] (metres, the motion's frame, in time order): a ring and a
  // post at each, and the planned path from the start (the origin) through them.
  setWaypoints(wps) {
    this.waypoints = wps.map((w) => ({x: w.x, y: w.y}));
    this.waypointGroup.clear();
    this.dirty = true;
    if (!wps.length) return;
    const mat = new THREE.MeshBasicMaterial({color: 0x3ee0c8});
    const ring = new THREE.RingGeometry(0.07, 0.11, 24);
    const post = new THREE.CylinderGeometry(0.012, 0.012, 0.5, 6);
    for (const w of wps) {
      const r = new THREE.Mesh(ring, mat);
      r.rotation.x = -Math.PI / 2;
      r.position.set(w.x, 0.006, -w.y);
      const p = new THREE.Mesh(post, mat);
      p.position.set(w.x, 0.25, -w.y);
      this.waypointGroup.add(r, p);
    }
    const pts = [new THREE.Vector3(0, 0.006, 0), ...wps.map((w) => new THREE.Vector3(w.x, 0.006, -w.y))];
    this.waypointGroup.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts),
                                          new THREE.LineDashedMaterial({color: 0x3ee0c8, dashSize: 0.1,
                                                                        gapSize: 0.06}))
        .computeLineDistances());
  }

  // The point of the ground under the client pixel (clientX, clientY) as the motion's [x, y]
  // (metres), or null when that ray misses the ground (above the horizon).
  groundAt(clientX, clientY) {
    const r = this.canvas.getBoundingClientRect();
    const ndc = new THREE.Vector2((clientX - r.left) / r.width * 2 - 1,
                                  -((clientY - r.top) / r.height) * 2 + 1);
    const ray = new THREE.Raycaster();
    ray.setFromCamera(ndc, this.camera);
    const hit = new THREE.Vector3();
    if (!ray.ray.intersectPlane(new THREE.Plane(new THREE.Vector3(0, 1, 0), 0), hit)) return null;
    if (hit.distanceTo(this.camera.position) > 100) return null;
    return [hit.x, -hit.z];
  }

  // The client pixel of the motion's ground point (x, y): the inverse of groundAt.
  project(x, y) {
    const v = new THREE.Vector3(x, 0, -y).project(this.camera);
    const r = this.canvas.getBoundingClientRect();
    return [r.left + (v.x + 1) / 2 * r.width, r.top + (1 - v.y) / 2 * r.height];
  }

  setFollow(on) {
    this.follow = on;
  }

  setSkeletonVisible(on) {
    this.showSkeleton = on;
    if (this.skeleton) this.skeleton.visible = on;
    this.dirty = true;
  }

  // The GLB export (ArrayBuffer) as a skinned mesh with its animation, or null to remove it.
  async setMeshData(buffer) {
    this.dirty = true;
    if (this.mesh) {
      this.scene.remove(this.mesh);
      this.mesh = null;
      this.mixer = null;
    }
    if (!buffer) return;
    const gltf = await new GLTFLoader().parseAsync(buffer, '');
    this.mesh = gltf.scene;
    this.scene.add(this.mesh);
    this.dirty = true;
    if (gltf.animations.length > 0) {
      this.mixer = new THREE.AnimationMixer(this.mesh);
      this.mixer.clipAction(gltf.animations[0]).play();
      this.mixer.setTime(this.frame >= 0 ? this.frame / this.fps : 0);
    }
  }
}
