// One drawn character: its world transform (CharacterFrame position + heading about +Z), what
// draws its pose, its label and an invisible box for picking. What draws the pose depends on
// the stream's format and on whether the type's geometry (GetTypeAssets) is known:
//   joint formats + geometry   a SkinnedMesh skinned on the GPU: the palette is the decoded
//                              joints → model × the assets' inverse bind matrices
//   joint formats, no geometry the skeleton as lines (joint to parent)
//   vertex formats + geometry  the mesh with the streamed (server-skinned) positions
//   vertex formats, no geometry the streamed vertices as points
// POSE_JOINTS_QUANTIZED_DELTA is a joint format whose records main.js resolves first (wire.js
// DeltaResolver: c.resolved).
import * as THREE from 'three';
import { CSS2DObject } from 'three/addons/renderers/CSS2DRenderer.js';

import { localToModel, palette } from './skeleton.js';
import { PoseFormat, decodePose } from './wire.js';

export const BODY_HEIGHT = 80; // the sample soldier is ~72 units tall; the pick box and label sit on this
export const BODY_RADIUS = 45;

const skinMaterial = new THREE.MeshStandardMaterial({ color: 0x9aa37a, roughness: 0.8, metalness: 0.05 });
const selectedMaterial = new THREE.MeshStandardMaterial({ color: 0xe0b040, roughness: 0.7, metalness: 0.05 });
const vertexMaterial = new THREE.MeshStandardMaterial({ color: 0x7fa0c0, roughness: 0.8, flatShading: true });
const selectedVertexMaterial = new THREE.MeshStandardMaterial({ color: 0xe0b040, roughness: 0.8, flatShading: true });
const lineMaterial = new THREE.LineBasicMaterial({ color: 0x304020 });
const pointMaterial = new THREE.PointsMaterial({ color: 0x305070, size: 2.5, sizeAttenuation: true });
const pickMaterial = new THREE.MeshBasicMaterial({ visible: false });

// Per type, what every character of it shares: decoder inputs and, once known, the geometry.
export class TypeModel {
  constructor(info, index) {
    this.index = index;
    this.info = info;
    this.joints = info.jointNames.length;
    this.decodeInfo = { joints: this.joints, vertices: info.numVertices, bindLocal: info.bindLocal };
    this.assets = null; // GetTypeAssets, when the server has it
    this.skinGeometry = null;
    this.vertexGeometry = null;
  }

  // assets: { positions, normals, skinIndices, skinWeights, triangles, inverseBind } (assets.js)
  setAssets(assets) {
    this.assets = assets;
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(assets.positions, 3));
    g.setAttribute('normal', new THREE.BufferAttribute(assets.normals, 3));
    g.setAttribute('skinIndex', new THREE.Uint16BufferAttribute(assets.skinIndices, 4));
    g.setAttribute('skinWeight', new THREE.BufferAttribute(assets.skinWeights, 4));
    g.setIndex(new THREE.BufferAttribute(assets.triangles, 1));
    this.skinGeometry = g;
  }
}

export class CharacterView {
  constructor(id, type, labels) {
    this.id = id;
    this.type = type;
    this.group = new THREE.Group();
    this.group.name = `character ${id}`;
    this.local = new Float32Array(7 * type.joints);
    this.model = new Float32Array(7 * type.joints);
    this.drawn = null; // the object drawing the pose
    this.drawnKind = '';
    this.selected = false;
    this.seen = 0; // the frame count when it was last in a frame
    this.state = '';
    this.position = new THREE.Vector3();
    this.heading = 0;

    const box = new THREE.Mesh(new THREE.BoxGeometry(2 * BODY_RADIUS, 2 * BODY_RADIUS, BODY_HEIGHT), pickMaterial);
    box.position.z = BODY_HEIGHT / 2;
    box.userData.characterId = id;
    this.pick = box;
    this.group.add(box);

    this.labelElement = document.createElement('div');
    this.labelElement.className = 'label';
    this.labelElement.dataset.id = String(id);
    this.label = new CSS2DObject(this.labelElement);
    this.label.position.set(0, 0, BODY_HEIGHT + 12);
    this.label.visible = labels;
    this.group.add(this.label);
    this.labelText = '';
  }

  dispose() {
    this.group.removeFromParent();
    this.label.element.remove();
    if (this.drawnKind === 'vertices-mesh' || this.drawnKind === 'points') this.drawn.geometry.dispose();
    if (this.drawnKind === 'lines') this.drawn.geometry.dispose();
    if (this.drawnKind === 'skinned') this.drawn.skeleton.dispose();
    this.pick.geometry.dispose();
  }

  // Applies one CharacterFrame (proto.js decodeFrame's object); throws a WireError on a bad pose.
  update(c, frameCount) {
    this.seen = frameCount;
    this.position.set(c.position.x, c.position.y, c.position.z);
    this.heading = c.heading;
    this.group.position.copy(this.position);
    this.group.rotation.set(0, 0, c.heading);
    const info = this.type.info;
    this.state = info.states[c.stateIndex] ?? '?';
    const text = `#${c.id} ${this.state} · ${info.sequences[c.sequenceIndex] ?? '?'} · ${c.frame.toFixed(1)}`;
    if (text !== this.labelText) {
      this.labelText = text;
      this.labelElement.textContent = text;
    }
    if (c.format === PoseFormat.POSE_NONE || c.pose.length === 0) return;
    if (c.format === PoseFormat.POSE_JOINTS_QUANTIZED_DELTA) {
      // Resolved against the stream's earlier frames by main.js's DeltaResolver (wire.js) before
      // this. A delta whose baseline is not held keeps the last pose drawn: the viewer reports
      // missing_baseline and keys follow. A record that does not decode is an error.
      const r = c.resolved;
      if (r?.status === 'ok') this.drawJoints(r.joints, false);
      else if (r?.error) throw r.error;
      return;
    }
    const pose = decodePose(c.format, c.pose, this.type.decodeInfo);
    if (pose.joints) this.drawJoints(pose.joints, c.format === PoseFormat.POSE_MODEL_F32);
    else if (pose.vertices) this.drawVertices(pose.vertices);
  }

  setSelected(on) {
    this.selected = on;
    this.labelElement.classList.toggle('selected', on);
    this.applyMaterial();
  }

  applyMaterial() {
    if (this.drawnKind === 'skinned') this.drawn.material = this.selected ? selectedMaterial : skinMaterial;
    if (this.drawnKind === 'vertices-mesh') this.drawn.material = this.selected ? selectedVertexMaterial : vertexMaterial;
  }

  use(kind, make) {
    if (this.drawnKind === kind) return this.drawn;
    if (this.drawn) {
      this.group.remove(this.drawn);
      if (this.drawnKind !== 'skinned') this.drawn.geometry.dispose();
    }
    this.drawn = make();
    this.drawnKind = kind;
    this.group.add(this.drawn);
    this.applyMaterial();
    return this.drawn;
  }

  drawJoints(joints, modelSpace) {
    const t = this.type;
    if (modelSpace) this.model.set(joints);
    else localToModel(joints, t.info.parents, this.model);
    if (t.assets) {
      this.use('skinned', () => {
        const bones = [];
        for (let j = 0; j < t.joints; ++j) bones.push(new THREE.Bone());
        const m = new THREE.SkinnedMesh(t.skinGeometry, skinMaterial);
        const skeleton = new THREE.Skeleton(bones);
        m.bind(skeleton, new THREE.Matrix4());
        m.bindMode = THREE.DetachedBindMode; // the palette is in model space, the group places it
        m.frustumCulled = false;
        // The palette is ours: model × inverse bind, written straight into the bone matrices
        // (three's own update would multiply the bones' world matrices instead).
        skeleton.update = () => {
          palette(this.model, t.assets.inverseBind, t.joints, skeleton.boneMatrices);
          if (skeleton.boneTexture) skeleton.boneTexture.needsUpdate = true;
        };
        return m;
      });
      return; // the renderer calls skeleton.update() before it draws

    }
    const lines = this.use('lines', () => {
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(6 * t.joints), 3));
      return new THREE.LineSegments(g, lineMaterial);
    });
    const p = lines.geometry.attributes.position;
    const parents = t.info.parents;
    for (let j = 0; j < t.joints; ++j) {
      const k = parents[j] < 0 ? j : parents[j];
      p.array.set(this.model.subarray(7 * j, 7 * j + 3), 6 * j);
      p.array.set(this.model.subarray(7 * k, 7 * k + 3), 6 * j + 3);
    }
    p.needsUpdate = true;
    lines.geometry.computeBoundingSphere();
  }

  drawVertices(vertices) {
    const t = this.type;
    if (t.assets && t.assets.positions.length === vertices.length) {
      const mesh = this.use('vertices-mesh', () => {
        const g = new THREE.BufferGeometry();
        g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(vertices.length), 3));
        g.setIndex(new THREE.BufferAttribute(t.assets.triangles, 1));
        const m = new THREE.Mesh(g, vertexMaterial);
        m.frustumCulled = false;
        return m;
      });
      mesh.geometry.attributes.position.array.set(vertices);
      mesh.geometry.attributes.position.needsUpdate = true;
      return;
    }
    const points = this.use('points', () => {
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(vertices.length), 3));
      const m = new THREE.Points(g, pointMaterial);
      m.frustumCulled = false;
      return m;
    });
    points.geometry.attributes.position.array.set(vertices);
    points.geometry.attributes.position.needsUpdate = true;
  }
}
