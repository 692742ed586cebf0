// The 3-D view: the bird of the flight's .glb (export.gltf: skinned mesh + the flight as
// keyframes, played with an AnimationMixer at the timeline's time), sky, ground, trail and
// targets; follow, orbit and side cameras; targets dragged in the side view.
//
// Axes are glTF's, as the exporter writes them: x_gltf = -z_world, y = Y (up), z_gltf = X.
import * as THREE from "three";
import { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { Line2 } from "three/examples/jsm/lines/Line2.js";
import { LineGeometry } from "three/examples/jsm/lines/LineGeometry.js";
import { LineMaterial } from "three/examples/jsm/lines/LineMaterial.js";
import type { FlightOut, TargetOut } from "./generated/api";

export type CameraMode = "follow" | "orbit" | "side";

/** A flight's ``animation.bin`` (studio/api.py, ANIMATION_FORMAT): the .glb's ``flight``
 * animation alone, as float32 views into the buffer. */
export interface FlightAnimation {
  frames: number;
  rig: string;
  joints: string[];
  geometryKey: string;
  flightId: string;
  times: Float32Array;
  translation: Float32Array;
  rotation: Float32Array;
  /** Per joint, in ``joints`` order: its rotation keys (x y z w per frame). */
  jointRotations: Float32Array[];
}

export function parseAnimation(buf: ArrayBuffer): FlightAnimation {
  const dv = new DataView(buf);
  const magic = String.fromCharCode(...new Uint8Array(buf, 0, 4));
  if (magic !== "BFAN" || dv.getUint32(4, true) !== 1) throw new Error(`not a version 1 animation (${magic})`);
  const h = dv.getUint32(8, true);
  const head = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 12, h))) as {
    frames: number;
    rig: string;
    joints: string[];
    geometry_key: string;
    flight_id: string;
  };
  const n = head.frames;
  let at = 12 + h;
  const take = (k: number): Float32Array => {
    const a = new Float32Array(buf, at, k);
    at += 4 * k;
    return a;
  };
  const times = take(n);
  const translation = take(3 * n);
  const rotation = take(4 * n);
  const jointRotations = head.joints.map(() => take(4 * n));
  if (at !== buf.byteLength) throw new Error(`animation: ${buf.byteLength} bytes, expected ${at}`);
  return { frames: n, rig: head.rig, joints: head.joints, geometryKey: head.geometry_key, flightId: head.flight_id, times, translation, rotation, jointRotations };
}

// As in export/video.py (the picture of the video and of the studio agree).
const CAMERA_DISTANCE = 7.0;
const CAMERA_ELEVATION = (10 * Math.PI) / 180;
const CAMERA_AZIMUTH = (25 * Math.PI) / 180;
const CAMERA_SMOOTHING = 1.0;
const SKY_TOP = new THREE.Color("#3a78c2");
const SKY_HORIZON = new THREE.Color("#cfe4f5");
const TRAIL_COLOR = "#e8452c";
const TARGET_COLOR = "#ffd400";
const TARGET_SPHERE = 0.6;
// The envelope's reach region in the side view: faint, under the trail and the targets.
const REGION_FILL = "#ffffff";
const REGION_OPACITY = 0.22;
/** Target colours by the envelope's verdict (core.envelope): inside, marginal, out of reach. */
export const VERDICT_COLORS: Record<string, string> = { reachable: TARGET_COLOR, marginal: "#ff9a1f", "out of reach": "#e0262a" };

/** World (X, Y, Z) -> glTF/three coordinates (Z 0: the plane of a planar flight). */
export function w2t(x: number, y: number, z = 0): THREE.Vector3 {
  return new THREE.Vector3(-z, y, x);
}

/** A flight's lateral positions (world Z, m): the series' z for a flight in 3-D, zeros for a
 * planar one (its answer sends none). */
export function lateral(s: FlightOut["series"]): number[] {
  return s.z ?? new Array<number>(s.t.length).fill(0);
}

/** The ground track of a flight in 3-D (rad, from +X toward -Z, continuous), with the steps
 * where it has no direction (null: at rest over the ground) given the last known one; null
 * for a planar flight. */
function groundTrack(s: FlightOut["series"]): number[] | null {
  const h = s.heading_deg;
  if (!h) return null;
  const out = new Array<number>(h.length);
  let last = h.find((v) => v !== null) ?? 0;
  for (let i = 0; i < h.length; i++) {
    const v = h[i];
    if (v !== null) last = v;
    out[i] = (last * Math.PI) / 180;
  }
  return out;
}

function interp(ts: number[], vs: number[], t: number): number {
  const n = ts.length;
  if (n === 0) return 0;
  if (t <= ts[0]) return vs[0];
  if (t >= ts[n - 1]) return vs[n - 1];
  let lo = 0;
  let hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (ts[mid] <= t) lo = mid;
    else hi = mid;
  }
  const u = (t - ts[lo]) / (ts[hi] - ts[lo]);
  return vs[lo] + u * (vs[hi] - vs[lo]);
}

function runningMean(v: number[], w: number): number[] {
  if (w <= 1) return v.slice();
  const half = Math.floor(w / 2);
  const n = v.length;
  const out = new Array<number>(n);
  for (let i = 0; i < n; i++) {
    let s = 0;
    for (let k = -half; k <= half; k++) s += v[Math.min(n - 1, Math.max(0, i + k))];
    out[i] = s / (2 * half + 1);
  }
  return out;
}

/** Whether WebGL here is a software rasterizer (SwiftShader, llvmpipe). */
function isSoftwareGL(): boolean {
  try {
    const gl = document.createElement("canvas").getContext("webgl2");
    if (!gl) return true;
    const ext = gl.getExtension("WEBGL_debug_renderer_info");
    const name = String(gl.getParameter(ext ? ext.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
    gl.getExtension("WEBGL_lose_context")?.loseContext();
    return /swiftshader|llvmpipe|software/i.test(name);
  } catch {
    return true;
  }
}

/** One tile of the meadow (/api/ground.png: export.video.ground_texture, the video's ground)
 * covers this many metres (export.video.GROUND_TILE). */
export const GROUND_TILE_M = 128;
/** Side of the drawn ground (m), and its colour until the meadow has loaded (its mean). */
const GROUND_SIZE_M = 4000;
const GROUND_MEAN = 0x5a6c43;
/** Light left in the bird's shadow on the ground: the video's (export.video, 0.3: the skylight's
 * share of the light on a horizontal surface under a clear sky, Erbs, Klein & Duffie 1982). */
const SHADE = 0.3;
/** Half the side of the shadow map's square around the bird (m), 1024 texels over it (8 mm
 * each): the shipped birds' spans (2.34 m at most) with room to spare; a bird wider than 8 m
 * has its shadow cut at the square's edge. */
const SHADOW_HALF_M = 4;
/** Where the sun stands, seen from what it lights (three/glTF axes; its height 58 deg). */
const SUN_DIRECTION = new THREE.Vector3(-40, 80, 30).normalize();

/** The meadow: mip-mapped (trilinear), so the far ground settles to its mean colour instead of
 * the moire a checkerboard drew, and anisotropic where a GPU makes it cheap. */
function meadowTexture(anisotropy: number, loaded: () => void): THREE.Texture {
  const tex = new THREE.TextureLoader().load("/api/ground.png", loaded);
  tex.wrapS = tex.wrapT = THREE.RepeatWrapping;
  tex.colorSpace = THREE.SRGBColorSpace;
  tex.minFilter = THREE.LinearMipmapLinearFilter;
  tex.magFilter = THREE.LinearFilter;
  tex.generateMipmaps = true;
  tex.anisotropy = anisotropy;
  tex.repeat.set(GROUND_SIZE_M / GROUND_TILE_M, GROUND_SIZE_M / GROUND_TILE_M);
  return tex;
}

function labelSprite(text: string): THREE.Sprite {
  const c = document.createElement("canvas");
  c.width = 128;
  c.height = 64;
  const g = c.getContext("2d")!;
  g.font = "bold 40px system-ui, sans-serif";
  g.textAlign = "center";
  g.textBaseline = "middle";
  g.lineWidth = 6;
  g.strokeStyle = "rgba(0,0,0,0.6)";
  g.strokeText(text, 64, 32);
  g.fillStyle = "#fff";
  g.fillText(text, 64, 32);
  const tex = new THREE.CanvasTexture(c);
  tex.colorSpace = THREE.SRGBColorSpace;
  const s = new THREE.Sprite(new THREE.SpriteMaterial({ map: tex, depthTest: false, transparent: true }));
  s.scale.set(2.4, 1.2, 1);
  s.renderOrder = 10;
  return s;
}

export class View3D {
  readonly renderer: THREE.WebGLRenderer;
  readonly software: boolean;
  readonly scene = new THREE.Scene();
  readonly persp = new THREE.PerspectiveCamera(35, 1, 0.05, 6000); // video.CAMERA_VIEW_ANGLE
  readonly ortho = new THREE.OrthographicCamera(-1, 1, 1, -1, -5000, 5000);
  private readonly orbit: OrbitControls;
  mode: CameraMode = "follow";

  private flight: FlightOut | null = null;
  private focusX: number[] = [];
  private focusY: number[] = [];
  private focusZ: number[] = [];
  /** The smoothed ground track of a flight in 3-D (rad), which the follow camera keeps to
   * its right as the video's does (export.video.camera_track); null: planar, the heading. */
  private focusTrack: number[] | null = null;
  private t = 0;
  private readonly sky: THREE.Mesh;
  private readonly ground: THREE.Mesh;
  /** The bird's shadow: a patch of ground around it that draws only the shade (a shadow map
   * of the sun's light, cast by the bird alone). */
  private readonly shadow: THREE.Mesh;
  private readonly sun: THREE.DirectionalLight;
  private readonly sideGround: THREE.Mesh;
  /** Each thermal's updraft edge at the bird's height: a ring of radius r2 about its
   * drifting axis (FlightOut.thermals), placed at the timeline's instant. */
  private readonly thermalRings: Line2[] = [];
  /** ... and the updraft as a faint column of that radius from the ground up past the bird,
   * so that a camera at the bird's height (follow, chase, side), which sees the ring edge-on,
   * still sees where the thermal stands. */
  private readonly thermalColumns: THREE.Mesh[] = [];
  private readonly trailAll: Line2;
  private readonly trailDone: Line2;
  private readonly targetsGroup = new THREE.Group();
  private targetMeshes: THREE.Mesh[] = [];
  private verdicts: string[] = [];
  private readonly region: THREE.Mesh;
  private readonly regionEdge: Line2;
  private readonly birdHolder = new THREE.Group();
  private readonly birdMarker: THREE.Mesh;
  private mixer: THREE.AnimationMixer | null = null;
  private clip: THREE.AnimationClip | null = null;
  /** The last bird's GPU resources, freed after the next draw (``disposeBird``). */
  private stale: Array<() => void> = [];
  private clipDuration = 0;
  private birdRoot: THREE.Object3D | null = null;
  /** The loaded bird's nodes by their glTF names (three sanitises ``Object3D.name``). */
  private birdNodes = new Map<string, THREE.Object3D>();
  birdFlightId: string | null = null;
  /** FlightOut.geometry_key of the loaded .glb: its mesh, skeleton and textures. */
  birdGeometryKey: string | null = null;
  /** The meadow's image has loaded (until then the ground is its mean colour). */
  groundLoaded = false;
  /** The shadow map was drawn in the last frame (its patch in view). */
  shadowDrawn = false;
  private readonly frustum = new THREE.Frustum();
  private readonly viewProjection = new THREE.Matrix4();
  private readonly shadowSphere = new THREE.Sphere();
  /** The loaded bird's textures (its material's colour atlas and normal map) and their
   * FlightOut.texture_key: a bird of another shape but the same key takes them as they are
   * (decoded and on the GPU already) from a .glb without images. */
  private held: { key: string; maps: Map<string, THREE.Texture> } | null = null;
  private sideZoom = 1;
  private sidePan = new THREE.Vector2(0, 0);
  private lastBird = new THREE.Vector3();
  private drag: { index: number } | { panFrom: THREE.Vector2; pan0: THREE.Vector2 } | null = null;
  private readonly raycaster = new THREE.Raycaster();
  private readonly lineMaterials: LineMaterial[] = [];
  private updating = false;
  private framed = false;
  private pending = false;
  /** How long the last draw took (ms). */
  drawMs = 0;
  private sideFrame = { cx: 0, cy: 0, halfW: 10, halfH: 5 };

  /** A target moved in the side view (done: the pointer was let go). */
  onTargetDrag: ((index: number, x: number, y: number, done: boolean) => void) | null = null;
  /** Called after every draw (labels laid over the view follow the camera). */
  onDrawn: (() => void) | null = null;
  /** A double click on an empty spot of the side view: add a target there. */
  onAddTarget: ((x: number, y: number) => void) | null = null;

  constructor(readonly canvas: HTMLCanvasElement) {
    // Software WebGL (SwiftShader: no GPU, as in headless test runs) pays dearly per pixel for
    // multisampling and anisotropic filtering; a GPU does not.
    this.software = isSoftwareGL();
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: !this.software });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.toneMapping = THREE.ACESFilmicToneMapping;
    this.scene.fog = new THREE.Fog(SKY_HORIZON, 250, 1800);

    // Sky: a gradient from the horizon colour to the zenith colour, following the camera.
    this.sky = new THREE.Mesh(
      new THREE.SphereGeometry(3000, 32, 16),
      new THREE.ShaderMaterial({
        side: THREE.BackSide,
        depthWrite: false,
        fog: false,
        uniforms: { top: { value: SKY_TOP }, horizon: { value: SKY_HORIZON } },
        vertexShader: "varying vec3 vDir; void main() { vDir = normalize(position); gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0); }",
        fragmentShader:
          "uniform vec3 top; uniform vec3 horizon; varying vec3 vDir; void main() { float h = clamp(vDir.y, 0.0, 1.0); gl_FragColor = vec4(mix(horizon, top, pow(h, 0.55)), 1.0); }",
      }),
    );
    this.sky.renderOrder = -1;
    this.scene.add(this.sky);

    this.scene.add(new THREE.HemisphereLight(0xe4f0ff, 0x6b7b4a, 2.4));
    const sun = new THREE.DirectionalLight(0xfff6e8, 2.4);
    sun.position.copy(SUN_DIRECTION).multiplyScalar(50);
    const fill = new THREE.DirectionalLight(0xdde8ff, 0.9);
    fill.position.set(40, -10, -30);
    this.scene.add(sun, fill, sun.target);
    this.sun = sun;
    // The sun's shadow map covers a small square around the bird (moved with it in setTime):
    // only the bird casts (castShadow on its meshes), only the shadow patch receives.
    this.renderer.shadowMap.enabled = true;
    this.renderer.shadowMap.type = THREE.PCFShadowMap;
    // Drawn only while its patch is in view (draw): a bird 20 m up seen from `follow` casts it
    // below the frame, and its pass cost 4 ms of a 46 ms frame in software GL.
    this.renderer.shadowMap.autoUpdate = false;
    sun.castShadow = true;
    sun.shadow.mapSize.set(1024, 1024);
    const cam = sun.shadow.camera;
    cam.left = cam.bottom = -SHADOW_HALF_M;
    cam.right = cam.top = SHADOW_HALF_M;
    cam.near = 1;
    cam.far = 1000;
    cam.updateProjectionMatrix();

    // The video's meadow. A flat plane under fixed lights has one shade: an unlit material
    // draws the texture's sunlit grass for a fraction of the per-pixel cost of a lit one; until
    // the image has come the ground is its mean colour.
    const groundMaterial = new THREE.MeshBasicMaterial({ color: GROUND_MEAN, toneMapped: false });
    const meadow = meadowTexture(this.software ? 1 : Math.min(8, this.renderer.capabilities.getMaxAnisotropy()), () => {
      groundMaterial.map = meadow;
      groundMaterial.color.set(0xffffff);
      groundMaterial.needsUpdate = true;
      this.groundLoaded = true;
      this.render();
    });
    this.ground = new THREE.Mesh(new THREE.PlaneGeometry(GROUND_SIZE_M, GROUND_SIZE_M), groundMaterial);
    this.ground.rotation.x = -Math.PI / 2;
    this.scene.add(this.ground);
    this.shadow = new THREE.Mesh(
      new THREE.PlaneGeometry(4 * SHADOW_HALF_M, 4 * SHADOW_HALF_M),
      new THREE.ShadowMaterial({ color: 0x000000, opacity: 1 - SHADE, depthWrite: false, toneMapped: false }),
    );
    this.shadow.rotation.x = -Math.PI / 2;
    this.shadow.receiveShadow = true;
    this.scene.add(this.shadow);

    // In the side view the ground plane is seen edge-on: a vertical band stands in for it.
    this.sideGround = new THREE.Mesh(
      new THREE.PlaneGeometry(8000, 2000),
      new THREE.MeshBasicMaterial({ color: 0x7d9a55, fog: false }),
    );
    this.sideGround.rotation.y = -Math.PI / 2;
    this.sideGround.visible = false;
    this.scene.add(this.sideGround);

    // Behind the trail (x_gltf 0) and in front of the side view's ground band (x_gltf 5).
    this.region = new THREE.Mesh(
      new THREE.BufferGeometry(),
      new THREE.MeshBasicMaterial({ color: REGION_FILL, transparent: true, opacity: REGION_OPACITY, depthWrite: false, side: THREE.DoubleSide, fog: false }),
    );
    this.region.rotation.y = -Math.PI / 2;
    this.region.position.x = 2;
    this.region.visible = false;
    this.regionEdge = this.line("#ffffff", 1.2, 0.75);
    this.regionEdge.position.x = 1.9;
    this.regionEdge.visible = false;
    this.scene.add(this.region, this.regionEdge);

    this.trailAll = this.line("#ffffff", 1.5, 0.55);
    this.trailDone = this.line(TRAIL_COLOR, 3, 1);
    this.scene.add(this.trailAll, this.trailDone, this.targetsGroup, this.birdHolder);

    this.birdMarker = new THREE.Mesh(
      new THREE.RingGeometry(0.8, 1.1, 32),
      new THREE.MeshBasicMaterial({ color: TRAIL_COLOR, depthTest: false, side: THREE.DoubleSide }),
    );
    this.birdMarker.rotation.y = -Math.PI / 2;
    this.birdMarker.renderOrder = 11;
    this.scene.add(this.birdMarker);

    this.persp.position.set(-6, 3, 6);
    this.orbit = new OrbitControls(this.persp, canvas);
    this.orbit.enableDamping = false;
    this.orbit.enabled = false;
    // Drawn on demand only (a paused page costs nothing); the orbit's own changes redraw.
    this.orbit.addEventListener("change", () => {
      if (!this.updating) this.render();
    });

    canvas.addEventListener("pointerdown", (e) => this.pointerDown(e));
    canvas.addEventListener("pointermove", (e) => this.pointerMove(e));
    canvas.addEventListener("pointerup", (e) => this.pointerUp(e));
    canvas.addEventListener("dblclick", (e) => this.doubleClick(e));
    canvas.addEventListener("wheel", (e) => this.wheel(e), { passive: false });
    new ResizeObserver(() => this.resize()).observe(canvas.parentElement ?? canvas);
    this.resize();
  }

  private line(color: string, width: number, opacity: number): Line2 {
    const geo = new LineGeometry();
    geo.setPositions([0, 0, 0, 0, 0, 0]);
    const mat = new LineMaterial({ color: new THREE.Color(color).getHex(), linewidth: width, transparent: opacity < 1, opacity });
    this.lineMaterials.push(mat);
    const l = new Line2(geo, mat);
    l.frustumCulled = false;
    return l;
  }

  private resize(): void {
    const parent = this.canvas.parentElement ?? this.canvas;
    const w = Math.max(1, parent.clientWidth);
    const h = Math.max(1, parent.clientHeight);
    this.renderer.setSize(w, h, false);
    this.persp.aspect = w / h;
    this.persp.updateProjectionMatrix();
    for (const m of this.lineMaterials) m.resolution.set(w, h);
    this.fitSide();
    this.render();
  }

  // --- the flight ---------------------------------------------------------------------
  setFlight(f: FlightOut): void {
    this.flight = f;
    const s = f.series;
    const pos: number[] = [];
    const z = lateral(s);
    for (let i = 0; i < s.t.length; i++) pos.push(-z[i], s.y[i], s.x[i]);
    if (pos.length < 6) pos.push(...pos);
    this.trailPositions = pos;
    this.trailAll.geometry.dispose();
    this.trailDone.geometry.dispose();
    const a = new LineGeometry();
    a.setPositions(pos);
    const b = new LineGeometry();
    b.setPositions(pos);
    this.trailAll.geometry = a;
    this.trailDone.geometry = b;
    this.ground.position.y = f.ground_y_m;
    while (this.thermalRings.length < f.thermals.length) {
      const ring = this.line("#ff9a3c", 2, 0.8);
      const pts: number[] = [];
      for (let i = 0; i <= 96; i++) {
        const a = (2 * Math.PI * i) / 96;
        pts.push(Math.cos(a), 0, Math.sin(a)); // a unit circle, level: scaled to r2 in setTime
      }
      (ring.geometry as LineGeometry).setPositions(pts);
      this.thermalRings.push(ring);
      this.scene.add(ring);
      // A unit cylinder, open, standing on y = 0: scaled to (r2, height, r2) in setTime.  Its
      // outer faces only: from inside the thermal (the follow camera of a bird circling in it)
      // the wall would only wash the whole view out; the ring is the cue there.
      const tube = new THREE.CylinderGeometry(1, 1, 1, 64, 1, true);
      tube.translate(0, 0.5, 0);
      const column = new THREE.Mesh(
        tube,
        new THREE.MeshBasicMaterial({ color: 0xff9a3c, transparent: true, opacity: 0.33, depthWrite: false, side: THREE.FrontSide, fog: false, toneMapped: false }),
      );
      this.thermalColumns.push(column);
      this.scene.add(column);
    }
    // The side view looks along +x_gltf (+Z toward the camera is -x_gltf): its ground band and
    // the envelope's region stand behind the farthest point of the path and of the targets.
    this.far = Math.max(0, ...z.map((v) => -v), ...this.targetsGroup.children.map((g) => g.position.x));
    this.placeBehind();
    this.shadow.position.y = f.ground_y_m + 0.03;
    const dt = s.t.length > 1 ? s.t[1] - s.t[0] : 0.02;
    const w = Math.max(1, Math.round(CAMERA_SMOOTHING / dt) | 1);
    this.focusX = runningMean(s.x, w);
    this.focusY = runningMean(s.y, w);
    this.focusZ = runningMean(z, w);
    const track = groundTrack(s);
    this.focusTrack = track ? runningMean(track, w) : null;
    // The side view is framed on the first flight of a scenario only: re-framing on every
    // flight would move the picture under a target being dragged.
    if (!this.framed && !this.drag) {
      this.frameSide();
      this.fitSide();
      this.framed = true;
    }
    this.setTime(Math.min(this.t, s.t[s.t.length - 1] ?? 0));
  }

  /** The trail's points as drawn (three/glTF axes, x y z per point; for tests). */
  trailPositions: number[] = [];

  /** x_gltf of the farthest point from the side view's camera (the path's and the targets'
   * largest -Z), and the side view's backdrop placed behind it. */
  private far = 0;

  private placeBehind(): void {
    const back = Math.max(this.far, ...this.targetsGroup.children.map((g) => g.position.x + TARGET_SPHERE * 4));
    this.sideGround.position.set(back + 5, (this.flight?.ground_y_m ?? 0) - 1000, 0);
    this.region.position.x = back + 2;
    this.regionEdge.position.x = back + 1.9;
  }

  setTargets(targets: number[][], reports: TargetOut[] | null, radius: number): void {
    for (const m of this.targetsGroup.children) {
      m.traverse((o) => {
        if (o instanceof THREE.Mesh || o instanceof THREE.Sprite) {
          o.geometry.dispose();
          (o.material as THREE.Material).dispose();
        }
      });
    }
    this.targetsGroup.clear();
    this.targetMeshes = [];
    targets.forEach(([x, y, z], i) => {
      const rep = reports?.[i];
      const ringColor = rep === undefined ? "#ffffff" : rep.reached ? "#2fbf4f" : "#e03030";
      const g = new THREE.Group();
      g.position.copy(w2t(Number(x), Number(y), Number(z ?? 0)));
      const sphere = new THREE.Mesh(
        new THREE.SphereGeometry(TARGET_SPHERE, 24, 16),
        new THREE.MeshStandardMaterial({ color: TARGET_COLOR, emissive: TARGET_COLOR, emissiveIntensity: 0.6 }),
      );
      sphere.userData.index = i;
      const ring = new THREE.Mesh(
        new THREE.TorusGeometry(Math.max(radius, 0.3), 0.06, 8, 64),
        new THREE.MeshBasicMaterial({ color: ringColor, transparent: true, opacity: 0.85 }),
      );
      ring.rotation.y = Math.PI / 2;
      ring.userData.ring = true;
      const label = labelSprite(`P${i + 1}`);
      label.position.set(0, Math.max(radius, 0.6) + 1.2, 0);
      g.add(sphere, ring, label);
      this.targetsGroup.add(g);
      this.targetMeshes.push(sphere);
      this.colourTarget(sphere, this.verdicts[i] ?? "");
    });
    this.placeBehind();
    this.scaleTargets();
    this.render();
  }

  /** The region the bird can reach from its start (world X, Y polygon; empty: none), shown
   * in the side view only. */
  setRegion(pts: Array<[number, number]>): void {
    this.region.geometry.dispose();
    if (pts.length >= 3) {
      const shape = new THREE.Shape(pts.map(([x, y]) => new THREE.Vector2(x, y)));
      this.region.geometry = new THREE.ShapeGeometry(shape);
      const edge = new LineGeometry();
      edge.setPositions(pts.flatMap(([x, y]) => [0, y, x]));
      this.regionEdge.geometry.dispose();
      this.regionEdge.geometry = edge;
    } else this.region.geometry = new THREE.BufferGeometry();
    this.hasRegion = pts.length >= 3;
    this.showRegion();
    this.render();
  }

  private hasRegion = false;

  private showRegion(): void {
    this.region.visible = this.regionEdge.visible = this.hasRegion && this.mode === "side";
  }

  /** Colour each target by its leg's verdict ("reachable", "marginal", "out of reach"; ""
   * for none yet). */
  setVerdicts(verdicts: string[], redraw = true): void {
    this.verdicts = verdicts;
    this.targetMeshes.forEach((m, i) => this.colourTarget(m, verdicts[i] ?? ""));
    if (redraw) this.render();
  }

  private colourTarget(m: THREE.Mesh, verdict: string): void {
    const c = new THREE.Color(VERDICT_COLORS[verdict] ?? TARGET_COLOR);
    const mat = m.material as THREE.MeshStandardMaterial;
    mat.color.copy(c);
    mat.emissive.copy(c);
  }

  /** Move target ``i`` without rebuilding (while dragging). */
  moveTarget(i: number, x: number, y: number, z = 0): void {
    const g = this.targetsGroup.children[i];
    if (g) g.position.copy(w2t(x, y, z));
    this.render();
  }

  get birdTextureKey(): string | null {
    return this.held?.key ?? null;
  }

  /** Load the bird of a flight's .glb (export.gltf) and play its animation at the time.
   * ``heldTextures``: the .glb's images are placeholders (/bird.glb) and its material takes the
   * textures held, which must be those of ``textureKey``. */
  async loadBird(buf: ArrayBuffer, flightId: string, geometryKey: string, textureKey: string, heldTextures = false): Promise<void> {
    if (heldTextures && this.held?.key !== textureKey) throw new Error(`no textures held for ${textureKey}`);
    const gltf = await new GLTFLoader().parseAsync(buf, "");
    const root = gltf.scene;
    const nodes = new Map<string, THREE.Object3D>();
    const maps = new Map<string, THREE.Texture>();
    const placeholders: THREE.Texture[] = [];
    root.traverse((o) => {
      if (o.name.startsWith("target.")) o.visible = false; // drawn by the studio, with the report
      if ((o as THREE.SkinnedMesh).isSkinnedMesh || (o as THREE.Mesh).isMesh) {
        o.frustumCulled = false; // the skeleton moves the mesh far from its bind-pose bounds
        o.castShadow = !o.name.startsWith("target");
        const mesh = o as THREE.Mesh;
        for (const m of (Array.isArray(mesh.material) ? mesh.material : [mesh.material]) as THREE.Material[]) {
          const slots = m as unknown as Record<string, unknown>;
          for (const slot of ["map", "normalMap"]) {
            const tex = slots[slot];
            if (!(tex instanceof THREE.Texture)) continue;
            if (heldTextures) {
              placeholders.push(tex);
              slots[slot] = this.held!.maps.get(slot) ?? null;
            } else maps.set(slot, tex);
          }
        }
      }
      if (typeof o.userData.name === "string") nodes.set(o.userData.name as string, o);
    });
    for (const tex of placeholders) tex.dispose(); // one pixel, never drawn
    const clip = gltf.animations.find((a) => a.name === "flight") ?? gltf.animations[0] ?? null;
    const keep = new Set(heldTextures ? this.held!.maps.values() : maps.values());
    this.disposeBird(keep);
    if (!heldTextures) this.held = { key: textureKey, maps };
    this.birdHolder.add(root);
    this.birdRoot = root;
    this.birdNodes = nodes;
    this.mixer = new THREE.AnimationMixer(root);
    this.play(clip);
    this.birdFlightId = flightId;
    this.birdGeometryKey = geometryKey;
    this.setTime(this.t);
  }

  private play(clip: THREE.AnimationClip | null): void {
    if (!this.mixer) return;
    this.mixer.stopAllAction();
    if (this.clip) this.mixer.uncacheClip(this.clip);
    this.clip = clip;
    this.clipDuration = clip ? clip.duration : 0;
    if (clip) this.mixer.clipAction(clip).play();
  }

  /** Animate the loaded bird with a flight's ``animation.bin`` instead of loading its .glb
   * (the same keys, on the same nodes); false, and nothing changed, if the bird held is not
   * the animation's (another geometry key, or a node missing). */
  animateBird(a: FlightAnimation): boolean {
    if (!this.birdRoot || !this.mixer || a.geometryKey !== this.birdGeometryKey) return false;
    const rig = this.birdNodes.get(a.rig);
    const joints = a.joints.map((n) => this.birdNodes.get(n));
    if (!rig || joints.some((j) => !j)) return false;
    const tracks: THREE.KeyframeTrack[] = [
      new THREE.VectorKeyframeTrack(`${rig.name}.position`, a.times, a.translation),
      new THREE.QuaternionKeyframeTrack(`${rig.name}.quaternion`, a.times, a.rotation),
      ...joints.map((j, k) => new THREE.QuaternionKeyframeTrack(`${j!.name}.quaternion`, a.times, a.jointRotations[k])),
    ];
    this.play(new THREE.AnimationClip("flight", -1, tracks));
    this.birdFlightId = a.flightId;
    this.setTime(this.t);
    return true;
  }

  /** What the loaded bird is made of, for tests: its mesh's rest positions (glTF axes, m, as
   * the .glb stores them), the key of its textures, and its colour atlas and normal map
   * sampled every ``step`` pixels (RGB 0..255, row by row from the top). */
  birdInfo(step = 8): { positions: number[]; textureKey: string | null; pixels: Record<string, number[]> } | null {
    if (!this.birdRoot) return null;
    let positions: number[] = [];
    const pixels: Record<string, number[]> = {};
    this.birdRoot.traverse((o) => {
      if (!(o as THREE.SkinnedMesh).isSkinnedMesh) return;
      const mesh = o as THREE.SkinnedMesh;
      positions = Array.from(mesh.geometry.getAttribute("position").array as Float32Array);
      const m = mesh.material as THREE.MeshStandardMaterial;
      for (const [slot, tex] of [["map", m.map], ["normalMap", m.normalMap]] as const) {
        const img = tex?.image as ImageBitmap | undefined;
        if (!img) continue;
        const c = document.createElement("canvas");
        c.width = img.width;
        c.height = img.height;
        const g = c.getContext("2d")!;
        g.drawImage(img, 0, 0);
        const data = g.getImageData(0, 0, img.width, img.height).data;
        const out: number[] = [];
        for (let y = 0; y < img.height; y += step)
          for (let x = 0; x < img.width; x += step) {
            const i = 4 * (y * img.width + x);
            out.push(data[i], data[i + 1], data[i + 2]);
          }
        pixels[slot] = out;
      }
    });
    return { positions, textureKey: this.held?.key ?? null, pixels };
  }

  /** World position (three/glTF axes, m) of the bird's node ``name`` (its glTF name) at time
   * t, as drawn (tests compare the .glb's clip with the one built from animation.bin). */
  nodeWorld(name: string, t: number): [number, number, number] | null {
    const o = this.birdNodes.get(name);
    if (!o || !this.mixer) return null;
    this.mixer.setTime(Math.min(Math.max(t, 0), Math.max(0, this.clipDuration - 1e-6)));
    this.birdHolder.updateMatrixWorld(true);
    const p = o.getWorldPosition(new THREE.Vector3());
    this.setTime(this.t);
    return [p.x, p.y, p.z];
  }

  /** Take the loaded bird out of the scene. Its geometry, materials and textures are freed
   * only after the next draw: by then the new bird's material has taken the same shader
   * program, which freeing the old material first would have destroyed (the new bird's first
   * frame then compiled it again, 130 ms of the page's thread here). Textures are freed too
   * (a material's dispose leaves them). */
  private disposeBird(keep: Set<THREE.Texture> = new Set()): void {
    for (const child of [...this.birdHolder.children]) {
      child.traverse((o) => {
        if (o instanceof THREE.Mesh) {
          const geometry = o.geometry as THREE.BufferGeometry;
          const mats = (Array.isArray(o.material) ? o.material : [o.material]) as THREE.Material[];
          this.stale.push(() => {
            geometry.dispose();
            for (const m of mats) {
              for (const v of Object.values(m)) if (v instanceof THREE.Texture && !keep.has(v)) v.dispose();
              m.dispose();
            }
          });
        }
      });
      this.birdHolder.remove(child);
    }
    this.mixer?.stopAllAction();
    this.mixer = null;
    this.clip = null;
    this.birdRoot = null;
    this.birdNodes = new Map();
    this.birdGeometryKey = null;
  }

  setBirdVisible(v: boolean): void {
    this.birdHolder.visible = v;
    this.render();
  }

  /** The bird's cg at time t (world X, Y, Z), from the flight's series. */
  birdAt(t: number): [number, number, number] {
    const s = this.flight?.series;
    if (!s) return [0, 0, 0];
    return [interp(s.t, s.x, t), interp(s.t, s.y, t), s.z ? interp(s.t, s.z, t) : 0];
  }

  setTime(t: number): void {
    this.t = t;
    if (this.mixer) this.mixer.setTime(Math.min(Math.max(t, 0), Math.max(0, this.clipDuration - 1e-6)));
    const s = this.flight?.series;
    if (s) {
      const n = s.t.length;
      let i = 0;
      while (i < n - 1 && s.t[i + 1] <= t) i++;
      (this.trailDone.geometry as LineGeometry).instanceCount = Math.max(0, i);
      const [x, y, z] = this.birdAt(t);
      const thermals = this.flight?.thermals ?? [];
      this.thermalRings.forEach((ring, k) => {
        const r = thermals[k]?.core_radius_m[i];
        ring.visible = r != null;
        if (r == null) return;
        ring.position.copy(w2t(thermals[k].axis_x_m[i], y, thermals[k].axis_z_m[i]));
        ring.scale.setScalar(r);
      });
      this.thermalColumns.forEach((column, k) => {
        const r = thermals[k]?.core_radius_m[i];
        column.visible = r != null;
        if (r == null) return;
        const floor = this.ground.position.y;
        column.position.copy(w2t(thermals[k].axis_x_m[i], floor, thermals[k].axis_z_m[i]));
        // From the ground to a quarter of the radius above the bird (at least 5 m).
        column.scale.set(r, Math.max(y - floor, 0) + Math.max(0.25 * r, 5), r);
      });
      const bird = w2t(x, y, z);
      // The shadow's patch and the sun's shadow map follow the bird (where its shadow falls:
      // from the bird along the sun's rays down to the ground).
      const drop = Math.max(0, bird.y - this.ground.position.y) / SUN_DIRECTION.y;
      this.shadow.position.x = bird.x - SUN_DIRECTION.x * drop;
      this.shadow.position.z = bird.z - SUN_DIRECTION.z * drop;
      this.sun.target.position.copy(bird);
      this.sun.position.copy(bird).addScaledVector(SUN_DIRECTION, 50);
      this.birdMarker.position.copy(bird);
      this.updateCamera(bird);
    }
    this.render();
  }

  // --- cameras ------------------------------------------------------------------------
  setMode(mode: CameraMode): void {
    this.mode = mode;
    this.orbit.enabled = mode === "orbit";
    const side = mode === "side";
    this.birdMarker.visible = side;
    this.sideGround.visible = side;
    this.ground.visible = !side;
    this.shadow.visible = !side;
    this.showRegion();
    (this.trailAll.material as LineMaterial).color.set(side ? "#24406a" : "#ffffff");
    (this.trailAll.material as LineMaterial).opacity = side ? 0.9 : 0.55;
    if (mode === "orbit") {
      const [x, y, z] = this.birdAt(this.t);
      const bird = w2t(x, y, z);
      this.orbit.target.copy(bird);
      this.persp.position.copy(bird).add(new THREE.Vector3(-8, 1.5, 6));
      this.lastBird.copy(bird);
      this.orbit.update();
    }
    this.fitSide();
    this.setTime(this.t);
  }

  private updateCamera(bird: THREE.Vector3): void {
    if (this.mode === "follow" && this.flight) {
      const s = this.flight.series;
      const fx = interp(s.t, this.focusX, this.t);
      const fy = interp(s.t, this.focusY, this.t);
      const fz = interp(s.t, this.focusZ, this.t);
      // The bird's forward and right directions over the ground (world X, Z): the heading's
      // +-X in the plane; in 3-D its smoothed ground track psi (from +X toward -Z), forward
      // (cos psi, -sin psi) and right (sin psi, cos psi), as video.camera_track.
      const h = this.flight.heading;
      const psi = this.focusTrack ? interp(s.t, this.focusTrack, this.t) : h > 0 ? 0 : Math.PI;
      const [fwdX, fwdZ, rightX, rightZ] = this.focusTrack ? [Math.cos(psi), -Math.sin(psi), Math.sin(psi), Math.cos(psi)] : [h, 0, 0, h];
      // Direction in the world frame (X, Y, Z) as video.camera_track, then to glTF axes.
      const ahead = Math.sin(CAMERA_AZIMUTH) * Math.cos(CAMERA_ELEVATION);
      const aside = Math.cos(CAMERA_AZIMUTH) * Math.cos(CAMERA_ELEVATION);
      const dX = ahead * fwdX + aside * rightX;
      const dY = Math.sin(CAMERA_ELEVATION);
      const dz = ahead * fwdZ + aside * rightZ;
      const focus = w2t(fx, fy, fz);
      this.persp.position.set(-(fz + dz * CAMERA_DISTANCE), fy + dY * CAMERA_DISTANCE, fx + dX * CAMERA_DISTANCE);
      this.persp.lookAt(focus);
    } else if (this.mode === "orbit") {
      const delta = bird.clone().sub(this.lastBird);
      this.persp.position.add(delta);
      this.orbit.target.add(delta);
      this.updating = true;
      this.orbit.update();
      this.updating = false;
    }
    this.lastBird.copy(bird);
  }

  /** Choose the side view's frame: the whole path, the targets and the ground. */
  private frameSide(): void {
    const s = this.flight?.series;
    let x0 = -10;
    let x1 = 10;
    let y0 = -5;
    let y1 = 5;
    if (s && s.x.length) {
      const xs = [...s.x, ...this.targetMeshes.map((m) => m.parent!.position.z)];
      const ys = [...s.y, ...this.targetMeshes.map((m) => m.parent!.position.y)];
      x0 = Math.min(...xs);
      x1 = Math.max(...xs);
      y0 = Math.min(...ys, this.flight!.ground_y_m);
      y1 = Math.max(...ys);
    }
    this.sideFrame = { cx: (x0 + x1) / 2, cy: (y0 + y1) / 2, halfW: ((x1 - x0) / 2) * 1.08 + 3, halfH: ((y1 - y0) / 2) * 1.15 + 3 };
  }

  /** Apply the frame to the orthographic camera (keeping it through resizes and drags). */
  private fitSide(): void {
    const parent = this.canvas.parentElement ?? this.canvas;
    const aspect = Math.max(1, parent.clientWidth) / Math.max(1, parent.clientHeight);
    const f = this.sideFrame;
    const cx = f.cx + this.sidePan.x;
    const cy = f.cy + this.sidePan.y;
    let halfW = f.halfW;
    let halfH = f.halfH;
    if (halfW / halfH > aspect) halfH = halfW / aspect;
    else halfW = halfH * aspect;
    halfW /= this.sideZoom;
    halfH /= this.sideZoom;
    this.ortho.left = -halfW;
    this.ortho.right = halfW;
    this.ortho.top = halfH;
    this.ortho.bottom = -halfH;
    // Looking along +x_gltf (from the bird's right side when it flies toward +X): world X
    // increases to the right of the screen, as in the trajectory plot.
    this.ortho.position.set(-1000, cy, cx);
    this.ortho.up.set(0, 1, 0);
    this.ortho.lookAt(0, cy, cx);
    this.ortho.updateProjectionMatrix();
    this.ortho.updateMatrixWorld();
    this.scaleTargets();
  }

  /** Frame the side view anew on the next flight (a new scenario was loaded). */
  refit(): void {
    this.framed = false;
    this.sideZoom = 1;
    this.sidePan.set(0, 0);
  }

  private scaleTargets(): void {
    const halfH = (this.ortho.top - this.ortho.bottom) / 2;
    this.birdMarker.scale.setScalar(halfH / 30);
    // Targets drawn to scale are specks in a 200 m wide side view: enlarge their spheres and
    // labels there (the rings keep the target radius to scale).
    const grow = this.mode === "side" ? Math.max(1, halfH / 25) : 1;
    for (const g of this.targetsGroup.children) {
      for (const c of g.children) if (!(c.userData.ring as boolean)) c.scale.setScalar(grow);
      const label = g.children.find((c) => c instanceof THREE.Sprite);
      if (label) label.scale.set(2.4 * grow, 1.2 * grow, 1);
    }
  }

  get camera(): THREE.Camera {
    return this.mode === "side" ? this.ortho : this.persp;
  }

  /** Ask for a redraw; every change of a frame is drawn once, at the next animation frame. */
  render(): void {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.draw();
    });
  }

  /** Draw now (tests and screenshots call this through ``render`` + a frame, or directly). */
  draw(): void {
    const t0 = performance.now();
    this.sky.position.copy(this.mode === "side" ? new THREE.Vector3(0, this.ortho.position.y, this.ortho.position.z) : this.persp.position);
    if (this.mode === "side") {
      this.sky.scale.setScalar(1);
      this.scene.fog = null;
    } else if (!this.scene.fog) {
      this.scene.fog = new THREE.Fog(SKY_HORIZON, 250, 1800);
    }
    const cam = this.camera;
    cam.updateMatrixWorld();
    this.frustum.setFromProjectionMatrix(this.viewProjection.multiplyMatrices(cam.projectionMatrix, cam.matrixWorldInverse));
    this.shadowSphere.set(this.shadow.position, 2 * SHADOW_HALF_M * Math.SQRT2); // the patch
    this.shadow.visible = this.mode !== "side" && this.birdHolder.visible; // no bird, no shadow
    this.shadowDrawn = this.shadow.visible && this.frustum.intersectsSphere(this.shadowSphere);
    this.renderer.shadowMap.needsUpdate = this.shadowDrawn;
    this.renderer.render(this.scene, cam);
    for (const free of this.stale.splice(0)) free(); // the last bird's, once the new one drew
    this.drawMs = performance.now() - t0;
    this.onDrawn?.();
  }

  /** Where the bird's cg is drawn, in CSS pixels of the canvas (for tests). */
  /** Each thermal's column as drawn at the current time (world axes, m): for tests. */
  thermalColumnsDrawn(): { visible: boolean; x: number; z: number; radius: number; bottom: number; top: number }[] {
    return this.thermalColumns.map((c) => ({
      visible: c.visible,
      x: c.position.z, // z_gltf = X
      z: -c.position.x, // x_gltf = -Z
      radius: c.scale.x,
      bottom: c.position.y,
      top: c.position.y + c.scale.y,
    }));
  }

  birdScreen(): { x: number; y: number } {
    const [x, y, z] = this.birdAt(this.t);
    const p = w2t(x, y, z).project(this.camera);
    const r = this.canvas.getBoundingClientRect();
    return { x: ((p.x + 1) / 2) * r.width, y: ((1 - p.y) / 2) * r.height };
  }

  /** Screen position (CSS px in the canvas) of target i, for tests and hints. */
  targetScreen(i: number): { x: number; y: number } | null {
    const g = this.targetsGroup.children[i];
    if (!g) return null;
    const p = g.position.clone().project(this.camera);
    const r = this.canvas.getBoundingClientRect();
    return { x: ((p.x + 1) / 2) * r.width, y: ((1 - p.y) / 2) * r.height };
  }

  // --- side view: drag targets, pan, zoom ----------------------------------------------
  private ndc(e: MouseEvent): THREE.Vector2 {
    const r = this.canvas.getBoundingClientRect();
    return new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
  }

  private planePoint(e: MouseEvent): [number, number] | null {
    this.raycaster.setFromCamera(this.ndc(e), this.ortho);
    const hit = new THREE.Vector3();
    const ok = this.raycaster.ray.intersectPlane(new THREE.Plane(new THREE.Vector3(1, 0, 0), 0), hit);
    return ok ? [hit.z, hit.y] : null;
  }

  private pickTarget(e: MouseEvent): number | null {
    // Generous picking: the nearest target within 14 px.
    let best: number | null = null;
    let bestD = 14;
    const r = this.canvas.getBoundingClientRect();
    this.targetMeshes.forEach((_, i) => {
      const p = this.targetScreen(i);
      if (!p) return;
      const d = Math.hypot(p.x - (e.clientX - r.left), p.y - (e.clientY - r.top));
      if (d < bestD) {
        best = i;
        bestD = d;
      }
    });
    return best;
  }

  private pointerDown(e: PointerEvent): void {
    if (this.mode !== "side") return;
    const i = this.pickTarget(e);
    this.canvas.setPointerCapture(e.pointerId);
    if (i !== null) this.drag = { index: i };
    else this.drag = { panFrom: new THREE.Vector2(e.clientX, e.clientY), pan0: this.sidePan.clone() };
  }

  private pointerMove(e: PointerEvent): void {
    if (this.mode !== "side") {
      this.canvas.style.cursor = this.mode === "orbit" ? "grab" : "default";
      return;
    }
    const d = this.drag;
    if (!d) {
      this.canvas.style.cursor = this.pickTarget(e) !== null ? "grab" : "default";
      return;
    }
    if ("index" in d) {
      const p = this.planePoint(e);
      if (p) {
        this.moveTarget(d.index, p[0], p[1]);
        this.onTargetDrag?.(d.index, p[0], p[1], false);
      }
    } else {
      const r = this.canvas.getBoundingClientRect();
      const perPx = (this.ortho.right - this.ortho.left) / r.width;
      this.sidePan.set(d.pan0.x - (e.clientX - d.panFrom.x) * perPx, d.pan0.y + (e.clientY - d.panFrom.y) * perPx);
      this.fitSide();
      this.render();
    }
  }

  private pointerUp(e: PointerEvent): void {
    const d = this.drag;
    this.drag = null;
    if (this.canvas.hasPointerCapture(e.pointerId)) this.canvas.releasePointerCapture(e.pointerId);
    if (d && "index" in d) {
      const p = this.planePoint(e);
      if (p) this.onTargetDrag?.(d.index, p[0], p[1], true);
    }
  }

  private doubleClick(e: MouseEvent): void {
    if (this.mode !== "side" || this.pickTarget(e) !== null) return;
    const p = this.planePoint(e);
    if (p) this.onAddTarget?.(p[0], p[1]);
  }

  private wheel(e: WheelEvent): void {
    if (this.mode !== "side") return;
    e.preventDefault();
    this.sideZoom = Math.min(40, Math.max(0.3, this.sideZoom * Math.exp(-e.deltaY * 0.0015)));
    this.fitSide();
    this.render();
  }

  resetSide(): void {
    this.sideZoom = 1;
    this.sidePan.set(0, 0);
    this.frameSide();
    this.fitSide();
    this.render();
  }
}
