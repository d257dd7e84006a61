// The 3D view: a WebGL renderer on the page's canvas, Z up (the wire's convention), a ground
// grid, an orbit camera, light, the label layer (CSS2DRenderer: labels are DOM elements), the
// world entities (the demo's enemy) and the shots, and picking.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { CSS2DRenderer } from 'three/addons/renderers/CSS2DRenderer.js';

export const BACKGROUND = 0xdfe3e8;
const SHOT_SECONDS = 0.6;

export class Scene {
  constructor(canvas, labelLayer) {
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    this.renderer.setClearColor(BACKGROUND);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(40, 1, 10, 20000);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(-250, -1300, 750);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.target.set(0, 0, 40);
    this.controls.update();

    const grid = new THREE.GridHelper(4000, 80, 0x8090a0, 0xb8c0c8);
    grid.rotation.x = Math.PI / 2; // GridHelper lies in XZ; the ground here is XY
    this.scene.add(grid);
    const axes = new THREE.AxesHelper(100);
    axes.position.z = 0.5;
    this.scene.add(axes);
    this.scene.add(new THREE.HemisphereLight(0xf0f4ff, 0x606050, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.8);
    sun.position.set(-600, -900, 1500);
    this.scene.add(sun);

    this.characters = new THREE.Group();
    this.scene.add(this.characters);
    this.entities = new Map(); // id -> mesh
    this.entityGroup = new THREE.Group();
    this.scene.add(this.entityGroup);
    this.shots = [];

    this.labels = new CSS2DRenderer({ element: labelLayer });
    this.raycaster = new THREE.Raycaster();
    this.fitted = false;
    this.resize();
    window.addEventListener('resize', () => this.resize());
  }

  resize() {
    const w = this.canvas.clientWidth || window.innerWidth;
    const h = this.canvas.clientHeight || window.innerHeight;
    this.renderer.setSize(w, h, false);
    this.labels.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }

  // Frames the camera on the characters (on their first frame, and on request: the F key).
  fit(views, always = false) {
    if ((this.fitted && !always) || views.length === 0) return;
    this.fitted = true;
    const box = new THREE.Box3();
    for (const v of views) box.expandByPoint(v.position);
    const centre = box.getCenter(new THREE.Vector3());
    const size = Math.max(box.max.x - box.min.x, box.max.y - box.min.y, 250) + 150;
    // From the south-south-west and above, far enough for the box to fill about 60 % of the view.
    const along = new THREE.Vector3(-0.25, -1, 0.7).normalize();
    const distance = (0.9 * size) / Math.tan(THREE.MathUtils.degToRad(this.camera.fov / 2)) / Math.max(1, this.camera.aspect);
    this.controls.target.set(centre.x, centre.y, 35);
    this.camera.position.copy(this.controls.target).addScaledVector(along, Math.max(distance, 400));
    this.controls.update();
  }

  // The snapshot's entities: an enemy is a red diamond, a player a blue one.
  setEntities(entities) {
    const alive = new Set();
    for (const e of entities) {
      alive.add(e.id);
      let mesh = this.entities.get(e.id);
      if (!mesh) {
        mesh = new THREE.Mesh(
          new THREE.OctahedronGeometry(18),
          new THREE.MeshStandardMaterial({ color: e.player ? 0x2060e0 : 0xd02020, roughness: 0.4 }),
        );
        mesh.name = `entity ${e.id}`;
        this.entities.set(e.id, mesh);
        this.entityGroup.add(mesh);
        mesh.position.set(e.position.x, e.position.y, e.position.z);
      }
      mesh.userData.target = new THREE.Vector3(e.position.x, e.position.y, e.position.z);
    }
    for (const [id, mesh] of this.entities) {
      if (alive.has(id)) continue;
      mesh.removeFromParent();
      mesh.geometry.dispose();
      this.entities.delete(id);
    }
  }

  // A shot: a tracer from `from` to `to` that fades out.
  addShot(from, to) {
    const g = new THREE.BufferGeometry().setFromPoints([from, to]);
    const line = new THREE.Line(g, new THREE.LineBasicMaterial({ color: 0xff3010, transparent: true }));
    this.scene.add(line);
    this.shots.push({ line, born: performance.now() });
  }

  // The character id under the canvas point (CSS pixels), or 0.
  pick(x, y) {
    const r = this.canvas.getBoundingClientRect();
    const ndc = new THREE.Vector2(((x - r.left) / r.width) * 2 - 1, -((y - r.top) / r.height) * 2 + 1);
    this.raycaster.setFromCamera(ndc, this.camera);
    const boxes = [];
    this.characters.traverse((o) => {
      if (o.userData.characterId) boxes.push(o);
    });
    const hit = this.raycaster.intersectObjects(boxes, false)[0];
    return hit ? hit.object.userData.characterId : 0;
  }

  render(dt) {
    // Entities glide to their last known place (the snapshot is polled a few times a second).
    const k = Math.min(1, dt * 6);
    for (const mesh of this.entities.values()) {
      if (mesh.userData.target) mesh.position.lerp(mesh.userData.target, k);
      mesh.rotation.z += dt * 2;
    }
    const now = performance.now();
    this.shots = this.shots.filter((s) => {
      const age = (now - s.born) / 1000;
      if (age > SHOT_SECONDS) {
        s.line.removeFromParent();
        s.line.geometry.dispose();
        s.line.material.dispose();
        return false;
      }
      s.line.material.opacity = 1 - age / SHOT_SECONDS;
      return true;
    });
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
    this.labels.render(this.scene, this.camera);
  }

  // For the browser tests: renders now and reads the canvas back (RGBA rows bottom-up as WebGL
  // gives them) with the camera's view-projection, so a test can project streamed positions.
  capture({ hideCharacters = false } = {}) {
    const was = this.characters.visible;
    this.characters.visible = !hideCharacters;
    this.renderer.render(this.scene, this.camera);
    const gl = this.renderer.getContext();
    const w = gl.drawingBufferWidth;
    const h = gl.drawingBufferHeight;
    const pixels = new Uint8Array(4 * w * h);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
    this.characters.visible = was;
    this.camera.updateMatrixWorld();
    const vp = new THREE.Matrix4().multiplyMatrices(this.camera.projectionMatrix, this.camera.matrixWorldInverse);
    let binary = '';
    for (let i = 0; i < pixels.length; i += 0x8000) binary += String.fromCharCode(...pixels.subarray(i, i + 0x8000));
    return { width: w, height: h, rgba: btoa(binary), viewProjection: Array.from(vp.elements) };
  }
}
