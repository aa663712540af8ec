"""Build the MJCF scene of a :class:`~deformbench.config.scene.SceneSpec` (builders only build).

The scene (dm_control.mjcf, MuJoCo 4) holds, on top of ``assets/scene.xml``:

- the object ``object``: a flexcomp (rod: 1D grid with bending elasticity and edge-length
  equalities; ring: 1D circle; sheet: 2D grid with ``elastic2d="stretch"``; in 3D the cable,
  a rod with ``dof="full"``, and the cloth, a 2D grid with ``elastic2d="both"``, stretching and
  bending), vertex bodies ``object_<v>``, lying in the plane z = radius + height at rest
  (straight, circular or flat). Rod and
  ring edges are springs of axial stiffness E A / l0 (or the stiffest the step allows), their
  equality rows' solref/solimp from :attr:`SceneSpec.edge_spring
  <deformbench.config.scene.SceneSpec.edge_spring>`. In a planar
  scene (no floor, no vertical gravity) the vertices have x/y slides only (flexcomp
  ``dof="2d"``: the object stays in the plane even when strands press on each other);
  otherwise full 3D slides;
- contact (``object.contact``): the flex collides with itself (``selfcollide="auto"``) and
  with the grippers' jaw pads ``gripper_<i>_pad_<k>`` (their contact forces count in the
  grasp wrench): two invisible boxes beside the clamped
  edge, as long as it and clear of the object by JAW_CLEARANCE, so they never touch the held
  edge or its neighbours at rest but stop other strands (and an object folding back over the
  grasp). Rod and ring only: a sheet's grasp is at its contour, where a pad would cut into the
  membrane. Contact bits: the flex has contype 1, conaffinity 3, the floor 1 / 1 and the pads
  2 / 0, so pads touch the object only and never the floor or each other;
- in 3D, N grippers ``gripper_<i>`` that move and turn in space: mocap bodies (position and
  quaternion), or free bodies (gravity compensated) driven toward a mocap target
  ``gripper_<i>_target`` by six Cartesian servos (:func:`_spatial_gripper`); their connects
  hold the held vertex and its neighbour (cable: position and tangent; the cable's twist is
  its own) or, on a cloth, the held vertex and its two grid neighbours (position and the
  whole local frame). No jaw pads: the held cloth or cable is stopped by its own contacts;
  3D flex contacts are found a radius early (margin = gap = radius), active only at touch;
- N planar grippers ``gripper_<i>`` at their held vertices: mocap bodies, or bodies with
  ``gripper_<i>_x``/``_y`` slides and a ``gripper_<i>_yaw`` hinge (declared in that order, so
  the slides stay world-aligned) driven by position servos ``gripper_<i>_<dof>_pos`` plus
  velocity feed-forward ``gripper_<i>_<dof>_vel``, or (team.dynamics) actuated bases on the
  same joints driven by motors ``gripper_<i>_<dof>_motor`` (:func:`_base_motors`), each base
  (a unicycle's axle) with a body disc ``gripper_<i>_body`` that collides with the obstacles
  and the other bases (:func:`_base_body`); their look
  is :data:`LOOK` on a frame body ``gripper_<i>_look`` (no contacts, no mass; its materials in ``assets/scene.xml``);
- the rigid grasp (``grippers.grasp: clamp``): connect equalities ``grasp_<i>_0`` (held vertex)
  and ``grasp_<i>_1`` (its neighbour along the chain) with body1 = the vertex, body2 = the
  gripper, so the constraint force rows are the force on the object from the gripper; each the
  stiffest spring the step allows, so the grasp's stiffness does not fall with the edge length.
  A weld to a flex vertex is never used (vertex bodies cannot rotate). A pin (``grasp: pin``,
  planar objects) is ``grasp_<i>_0`` alone: the held vertex stays at the gripper's origin and
  the object turns freely about it (a pin joint; no jaw pads, which would stop the turn);
- mocap ghost markers ``ghost_<i>`` (a non-colliding site each) for the desired shape;
- the world's obstacles ``obstacle_<k>`` (:func:`_obstacles`): upright cylinders and boxes that
  the object, the jaw pads and the bases' body discs collide with; a moving one is a mocap body
  the plant moves;
- a top-down camera ``top`` and a ``perspective`` one (from the front and above, for 3D
  scenes), a ground plane ``floor`` (colliding only with a Floor, which also
  locks the rod's twist joints and selects the elliptic friction cone);
- options: the discrete integrator with Newton (the only pairing MuJoCo 4 supports for flex
  elasticity), the step dt and gravity (zero by default).

Gripper bodies are world-aligned at the model's reference configuration; the gripper's angle is
theta_i = theta0_i + (its yaw), theta0_i the rest angle of its tangent edge.
"""

from __future__ import annotations

import functools
import math
import pickle
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np
from dm_control import mjcf

from deformbench.config import topology
from deformbench.config.objects import GRID_KINDS
from deformbench.config.scene import SceneSpec
from deformbench.errors import PhysicsError

__all__ = ["ASSETS", "LOOK", "Scene", "add_obstacles", "build", "cameras", "fit_view", "look", "obstacle_pose"]

#: The folder of static MJCF pieces (package data; the repository's top-level assets/ links here).
ASSETS = Path(str(resources.files("deformbench") / "assets"))
#: The look of one gripper, visual only, in its frame (+x along the held edge): (name, geom type,
#: size, position, material of assets/scene.xml) of a palm disc and two jaws, m.
LOOK = (("palm", "cylinder", (0.03, 0.004), (0.0, 0.0, 0.02), "gripper_palm"),
        ("jaw_left", "box", (0.03, 0.005, 0.01), (0.01, 0.016, 0.006), "gripper_jaw"),
        ("jaw_right", "box", (0.03, 0.005, 0.01), (0.01, -0.016, 0.006), "gripper_jaw"))

OBJECT = "object"
CAMERA = "top"
#: The perspective camera: from the front (-y), ELEVATION degrees above the horizon, aimed
#: VIEW_RAISE view above the object's rest plane, PERSPECTIVE_DISTANCE times as far as the top
#: camera is high.
PERSPECTIVE, ELEVATION, VIEW_RAISE, PERSPECTIVE_DISTANCE = "perspective", 35.0, 0.3, 1.3
#: Flex elasticity of the 2D objects: the sheet stretches in its plane; the cloth also bends
#: (without bending it crumples into sharp creases: see docs/physics.md).
ELASTIC2D = {"sheet": "stretch", "cloth": "both"}
#: The six Cartesian servo axes of a 3D position gripper: translations, then rotations.
AXES = ("x", "y", "z", "rx", "ry", "rz")
FLOOR = "floor"
DOFS = ("x", "y", "yaw")
#: A unicycle base: its wrist's (the gripper's) mass and inertia over the base's, and its lateral
#: damper's gain over the forward servo's (the nonholonomic constraint, :func:`_unicycle`).
WRIST_MASS, LATERAL = 0.1, 1000.0
GHOST_RADIUS = 0.012
#: Half side of the ground plane, in views (wide enough to reach the perspective camera's horizon).
FLOOR_SIZE = 12.0
FOVY = 45.0
#: Contact bits (contype, conaffinity): the flex meets the floor, itself and the jaw pads;
#: pads meet only the flex; obstacles meet the flex (even one without contact of its own,
#: which then takes FLOOR_BITS), the pads and the actuated bases' body discs (obstacles, the
#: floor and mocap grippers are all static: MuJoCo collides no two of them); a body disc meets
#: the obstacles and the other bases' discs only (bit 4: neither the object nor the floor).
FLEX_BITS, FLOOR_BITS, JAW_BITS, OBSTACLE_BITS, BASE_BITS = (1, 3), (1, 1), (2, 0), (1, 6), (4, 4)
#: An obstacle's column: half its height at least, m (it stands on z = 0 and reaches at least
#: twice the object's rest plane).
OBSTACLE_HALF_HEIGHT = 0.05
#: Gap between a jaw pad and the held edge's surface, in object radii; the pad's half
#: thickness, in object radii.
JAW_CLEARANCE, JAW_HALF = 0.5, 0.5
#: Friction of the object on itself and on the jaws (sliding, torsional, rolling).
OBJECT_FRICTION = (0.5, 0.005, 0.0001)
#: A rod's or ring's contact impedance (solimp d0, d_width, width m, midpoint, power): 0.99 from
#: 0.1 mm of overlap on, instead of MuJoCo's default (0.9, 0.95, 0.001): the same contact on
#: every supported MuJoCo. 4.2 merges duplicate flex contacts ("Removing duplicates softens
#: contacts toward solref / solimp", changelog 4.2.0, Deformables), which under the default
#: let check-physics' crowded rod and ring overlap by 0.23 r and 0.16 r (docs/physics.md,
#: "Contact").
CONTACT_SOLIMP = (0.95, 0.99, 0.0001, 0.5, 2.0)


#: The names of the scene's elements, each a function of its indices: gripper i, its jaw pad k,
#: its contact sensor, the mocap target of a 3D servo gripper, ghost i, connect k of gripper i,
#: object vertex v, obstacle k (its geom, and the mocap body of a moving one), the body disc of
#: actuated base i.
gripper, pad, pad_sensor, target_body, ghost, grasp, vertex, obstacle, base_body = (template.format for template in (
    "gripper_{}", "gripper_{}_pad_{}", "gripper_{}_contacts", "gripper_{}_target", "ghost_{}", "grasp_{}_{}",
    f"{OBJECT}_{{}}", "obstacle_{}", "gripper_{}_body"))


@dataclass(frozen=True, eq=False)
class Scene:
    """A built scene: the MJCF model and what the plant needs to know about it.

    Attributes:
        spec: the :class:`SceneSpec` it was built from.
        mjcf: the dm_control.mjcf RootElement (edit freely before :meth:`compile`), made on
            first access: a scene whose tree nobody asked for compiles from the XML of its
            spec, made once per spec in a process (:func:`_xml`; the same bytes the tree writes).
        grasp: (N,) the vertex each gripper holds, in chain order.
        edges: (N, 2) the tangent edge (from, to) of each gripper (the clamped one; under a pin
            the edge that sets the gripper's rest angle only).
        clamped: (N, K) the vertices each gripper's connects hold, its held vertex first (K = 2;
            3 for the cloth; 1 under a pin: :func:`~deformbench.config.topology.clamped`).
        rest: (V, 3) rest vertex positions (the model's reference configuration), m.
        start: (V, 3) vertex positions at t = 0 (the spec's start shape, or ``rest``), m.
        theta0: (N,) rest angle of each gripper's tangent edge, rad.
    """

    spec: SceneSpec
    grasp: tuple[int, ...]
    edges: np.ndarray
    clamped: np.ndarray
    rest: np.ndarray
    start: np.ndarray
    theta0: np.ndarray

    @property
    def N(self) -> int:
        return len(self.grasp)

    def __reduce__(self):
        """A scene pickles as its spec and is built again from it (dm_control's MJCF elements
        do not unpickle): edits made to ``mjcf`` after :func:`build` are not kept."""
        return build, (self.spec,)

    @functools.cached_property
    def mjcf(self) -> mjcf.RootElement:
        return _tree(self)

    def compile(self) -> mujoco.MjModel:
        """Compile the MJCF with MuJoCo into a plain MjModel (a ring with a straight rest
        shape: see :func:`_straight_rest_ring`): the tree's, edits included, once it was handed
        out, and otherwise the spec's XML."""
        tree = self.__dict__.get("mjcf")  # cached_property's slot: set once the tree was handed out
        try:
            xml, assets = _written(tree) if tree is not None else _xml(self)
            m = mujoco.MjModel.from_xml_string(xml, assets)
        except (ValueError, mujoco.FatalError) as exc:  # what validation could not foresee
            raise PhysicsError(_compile_error(self.spec.object.kind, str(exc))) from None
        if self.spec.object.kind == "ring":
            _straight_rest_ring(m, self.spec.object.vertices)
        if self.spec.object.drag:
            _vertex_drag(m, self.spec.object.drag, len(self.rest))
        return m


def _compile_error(kind: str, text: str) -> str:
    """The one-line message of a MuJoCo compile error ``text`` (its first line quoted, with the
    element it names), located at the object section, whose keys make the model."""
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()] or ["(no message)"]
    where = f" ({lines[1]} of the generated model)" if len(lines) > 1 else ""
    return (f"object: MuJoCo cannot compile the scene of this {kind}: \"{lines[0]}\"{where}; change "
            "the object section (docs/physics.md lists MuJoCo's compile rules deformbench checks)")


def _straight_rest_ring(m: mujoco.MjModel, vertices: int) -> None:
    """Zero the ring's stored rest curvature, so its bending energy is k |kb|^2 everywhere.

    MuJoCo 4 keeps only the magnitude |kb0| of a closed loop's rest curvature (XMLreference,
    flex/elasticity: "only the curvature magnitude |kb0| is held and its bending plane is
    free"), so the energy k (|kb| - |kb0|)^2 has a kink where a vertex's turning changes sign
    and dips after it (a one-sample force spike in a run). A loop with straight rest shape has
    the same planar mechanics: sum_v (kappa - kappa0)^2 and sum_v kappa^2 differ by a constant
    since the turning of a closed curve sums to 2 pi; the circle stays an equilibrium. The
    records are ``flex_bending`` rows of 10 numbers per adjacent vertex pair, columns 6 and 7
    holding |kb0| = 2 tan(pi / V) (checked here, since the layout is not documented).
    """
    for f in np.flatnonzero(m.flex_dim == 1):
        a = m.flex_bendingadr[f]
        n = int(m.flex_bending[a])
        records = m.flex_bending[a + 1:a + 1 + 10 * n].reshape(n, 10)
        if not np.allclose(records[:, 6:8], 2.0 * math.tan(math.pi / vertices)):
            raise RuntimeError("unexpected layout of MuJoCo's flex_bending for the ring (MuJoCo "
                               "version change?): cannot give it a straight rest shape")
        records[:, 6:8] = 0.0


def _vertex_drag(m: mujoco.MjModel, drag: float, vertices: int) -> None:
    """Give every slide joint of the object's vertex bodies the damping c m_v (N s/m), c =
    ``drag`` (1/s), m_v the vertex's mass: the force -c m_v v on each vertex, so a free object's
    momentum decays as exp(-c t).

    MuJoCo refuses joint damping on a flexcomp's vertex bodies in the model file (a compile
    error), so it is set on the compiled model; the discrete integrator treats joint damping
    implicitly (the velocity falls by 1 / (1 + c dt) a step without other forces), so any drag
    is stable. The twist hinges of a cable keep none (the drag acts on translation). The medium
    (option viscosity) is not used: it acts on every body of the scene, grippers too, with a
    force set by each body's inertia box rather than its mass.
    """
    for v in range(vertices):
        b = m.body(vertex(v)).id
        a, n = m.body_dofadr[b], m.body_dofnum[b]
        m.dof_damping[a:a + n] = drag * m.body_mass[b]


def build(spec: SceneSpec) -> Scene:
    """Build the scene for ``spec`` (its MJCF tree on first use of :attr:`Scene.mjcf`). Raises
    ValueError for an inconsistent grasp."""
    grasp_v, edges, held = topology.held(spec)
    rest = topology.rest_vertices(spec.object)
    start = spec.object.start_vertices()
    start = rest if start is None else start
    d = rest[edges[:, 1]] - rest[edges[:, 0]]
    theta0 = np.arctan2(d[:, 1], d[:, 0])
    for a in (edges, held, rest, start, theta0):
        a.flags.writeable = False
    return Scene(spec=spec, grasp=tuple(grasp_v), edges=edges, clamped=held, rest=rest, start=start, theta0=theta0)


def _written(tree: mjcf.RootElement) -> tuple[str, dict]:
    """(XML, assets) of an MJCF tree, as MjModel.from_xml_string takes them."""
    return tree.to_xml_string(), tree.get_assets()


@functools.lru_cache(maxsize=16)
def _xml_of(key: bytes) -> tuple[str, dict]:
    """(XML, assets) of the scene of the pickled spec ``key`` (see :func:`_xml`)."""
    return _written(_tree(build(pickle.loads(key))))


def _xml(scene: Scene) -> tuple[str, dict]:
    """(XML, assets) of the MJCF tree of ``scene``, made once per spec in a process: a spec's
    pickle holds every value the tree is built from, so equal bytes are the same scene (a
    sweep's seeds, a vectorised environment's copies and a comparison's laws share one). A
    spec that does not pickle (a user's object in it) has its tree built each time."""
    try:
        key = pickle.dumps(scene.spec)
    except (pickle.PicklingError, TypeError, AttributeError):
        return _written(_tree(scene))
    return _xml_of(key)


def _tree(scene: Scene) -> mjcf.RootElement:
    """The MJCF tree of ``scene`` (the module's docstring)."""
    spec = scene.spec
    obj = spec.object
    grasp_v, edges, held, rest, theta0 = scene.grasp, scene.edges, scene.clamped, scene.rest, scene.theta0
    pinned = spec.grippers.pinned
    grasp_spring = spec.grasp_spring
    root = mjcf.from_path(str(ASSETS / "scene.xml"))
    _options(root, spec)
    view = spec.view if spec.view is not None else fit_view(rest)
    _floor_and_camera(root, spec, view)
    _object(root, spec)
    for i, v in enumerate(grasp_v):
        body = (_spatial_gripper if obj.spatial else _gripper)(root, spec, i, rest[v])
        look(body, i, theta0[i])
        if obj.contact and obj.kind in ("rod", "ring") and not pinned:
            _jaw_pads(body, spec, i, theta0[i], 1.0 if edges[i, 0] == v else -1.0)
        # the net wrench of the gripper's contacts (its jaw pads) on the object, found by MuJoCo
        # at each step: (found, force, torque, position), world frame, from the gripper on it
        root.sensor.add("contact", name=pad_sensor(i), subtree1=body, data="found force torque pos",
                        reduce="netforce")
        for k, w in enumerate(held[i].tolist()):
            root.equality.add("connect", name=grasp(i, k), body1=vertex(w), body2=body,
                              anchor=[0, 0, 0], solref=list(grasp_spring.solref),
                              solimp=list(grasp_spring.solimp))
    if spec.ghosts:
        for i, v in enumerate(grasp_v):
            g = root.worldbody.add("body", name=ghost(i), mocap=True, pos=rest[v])
            g.add("site", name=ghost(i), type="sphere", size=[GHOST_RADIUS], material="ghost",
                  group=2)
    _obstacles(root, spec)
    if spec.floor is not None and obj.kind == "rod":
        for name in _twist_joints(obj.vertices):
            root.equality.add("joint", joint1=name)
    return root


def _obstacles(root, spec: SceneSpec) -> None:
    """The world's obstacles (:func:`add_obstacles`), as tall as the object's rest plane needs,
    their contacts as stiff as the object's own (the stiffest solref the step allows,
    :data:`CONTACT_SOLIMP`)."""
    add_obstacles(root, spec.obstacles, max(OBSTACLE_HALF_HEIGHT, spec.object.radius + spec.object.rest_height),
                  contype=OBSTACLE_BITS[0], conaffinity=OBSTACLE_BITS[1], condim=3, solref=[2.0 * spec.dt, 1.0],
                  solimp=list(CONTACT_SOLIMP))


def add_obstacles(root, obstacles, half: float, **contact) -> None:
    """``obstacles`` (:class:`~deformbench.world.Obstacle`) as upright cylinders (circles) and
    boxes of half height ``half``, m, standing on z = 0: static ones geoms of the world body,
    moving ones a mocap body each (after every other mocap body, so theirs are the last mocap
    rows), placed at t = 0 (:func:`obstacle_pose`); ``contact``: their geoms' contact
    attributes (contype, conaffinity, ...)."""
    for k, o in enumerate(obstacles):
        size = [o.radius, half] if o.shape == "circle" else [*o.half, half]
        pos, quat = obstacle_pose(o, 0.0, half)
        place = {"pos": pos, "quat": quat}
        parent = root.worldbody
        if o.motion.moves:
            parent = root.worldbody.add("body", name=obstacle(k), mocap=True, **place)
            place = {}
        parent.add("geom", name=obstacle(k), type="cylinder" if o.shape == "circle" else "box", size=size,
                   material="obstacle", **contact, **place)


def obstacle_pose(o, t, half: float) -> tuple[np.ndarray, np.ndarray]:
    """The position (..., 3) and quaternion (4,) of obstacle ``o`` of half height ``half`` at the
    time(s) ``t`` (a float or (T,))."""
    xy = np.asarray(o.motion.at(t), dtype=float)
    pos = np.concatenate([xy, np.full((*xy.shape[:-1], 1), half)], axis=-1)
    return pos, np.array([math.cos(o.angle / 2), 0.0, 0.0, math.sin(o.angle / 2)])


def _options(root, spec: SceneSpec) -> None:
    o = root.option
    o.timestep = spec.dt
    o.integrator = "discrete"
    o.solver = "Newton"
    o.gravity = list(spec.effective_gravity)
    if spec.floor is not None:
        o.cone = "elliptic"
    frame = getattr(root.visual, "global")  # a Python keyword as an MJCF element name
    frame.offwidth, frame.offheight = spec.width, spec.height


def fit_view(rest: np.ndarray) -> float:
    """Half side of the framed square: the object's extent with a margin, m."""
    return 1.25 * float(np.max(np.abs(rest[:, :2]))) + 0.1


def _floor_and_camera(root, spec: SceneSpec, view: float) -> None:
    collide = spec.floor is not None
    friction = spec.floor.friction if collide else 1.0
    contype, conaffinity = FLOOR_BITS if collide else (0, 0)
    root.worldbody.add("geom", name=FLOOR, type="plane", size=[FLOOR_SIZE * view, FLOOR_SIZE * view, 0.1],
                       material="ground", contype=contype, conaffinity=conaffinity,
                       condim=3, friction=[friction, 0.005, 0.0001])
    cameras(root, spec.width, spec.height, view, spec.object.radius + spec.object.rest_height)


def cameras(root, width: int, height: int, view: float, plane: float) -> None:
    """The ``top`` camera framing the square of half side ``view`` m in frames of ``width`` x
    ``height`` pixels, and the ``perspective`` one, for an object resting at z = ``plane`` m."""
    aspect = width / height
    half = view if aspect >= 1 else view / aspect  # the square fits the shorter side
    above = half / math.tan(math.radians(FOVY) / 2)  # the top camera's height, m
    root.worldbody.add("camera", name=CAMERA, pos=[0, 0, above], xyaxes=[1, 0, 0, 0, 1, 0],
                       fovy=FOVY)
    # from the front (-y), above at ELEVATION, aimed at the point VIEW_RAISE view over the object
    e = math.radians(ELEVATION)
    aim = np.array([0.0, 0.0, plane + VIEW_RAISE * view])
    back = PERSPECTIVE_DISTANCE * above * np.array([0.0, -math.cos(e), math.sin(e)])
    root.worldbody.add("camera", name=PERSPECTIVE, pos=aim + back,
                       xyaxes=[1, 0, 0, 0, math.sin(e), math.cos(e)], fovy=FOVY)


def _object(root, spec: SceneSpec) -> None:
    obj = spec.object
    fc = root.worldbody.add("flexcomp", name=OBJECT, radius=obj.radius, mass=obj.mass,
                            material="object", pos=[0, 0, obj.radius + obj.rest_height],
                            dof="2d" if spec.planar else "full")
    n, h = obj.vertices, obj.spacing
    if obj.kind in GRID_KINDS:
        fc.type, fc.dim, fc.count, fc.spacing = "grid", 2, [n, n, 1], [h, h, h]
        fc.elasticity.elastic2d = ELASTIC2D[obj.kind]
        fc.elasticity.thickness = 2 * obj.radius
    else:
        fc.dim = 1
        fc.type, fc.count = ("circle", [n + 1, 1, 1]) if obj.kind == "ring" else ("grid", [n, 1, 1])
        fc.spacing = [h, h, h]
        edge = spec.edge_spring
        fc.edge.equality = "true"
        fc.edge.solref, fc.edge.solimp = list(edge.solref), list(edge.solimp)
    fc.elasticity.young = obj.young
    fc.elasticity.poisson = obj.poisson
    fc.elasticity.damping = obj.damping
    c = fc.contact
    if spec.floor is None and not obj.contact and not spec.obstacles:
        c.contype, c.conaffinity, c.selfcollide = 0, 0, "none"
        return
    c.contype, c.conaffinity = FLEX_BITS if obj.contact else FLOOR_BITS
    c.selfcollide = "auto" if obj.contact else "none"
    c.condim = 3
    friction = spec.floor.friction if spec.floor is not None else OBJECT_FRICTION[0]
    c.friction = [friction, *OBJECT_FRICTION[1:]]
    c.solref = [2.0 * spec.dt, 1.0]  # the stiffest contact MuJoCo's refsafe allows
    if obj.kind in ("rod", "ring"):  # the cloth keeps MuJoCo's default on its table
        c.solimp = list(CONTACT_SOLIMP)
    if spec.contact_margin:  # contacts found a radius early, active only at touch: no step of delay
        c.margin = c.gap = spec.contact_margin


def _gripper(root, spec: SceneSpec, i: int, pos: np.ndarray):
    """Planar gripper i at ``pos``: a mocap body, or a body on slides x, y and hinge z with
    position servos and velocity feed-forward."""
    g = spec.grippers
    name = gripper(i)
    if g.actuation == "unicycle":
        return _unicycle(root, spec, name, pos)
    if g.actuation == "mocap":
        body = root.worldbody.add("body", name=name, mocap=True, pos=pos)
    else:
        body = root.worldbody.add("body", name=name, pos=pos)
        body.add("inertial", pos=[0, 0, 0], mass=g.mass, diaginertia=[g.inertia] * 3)
        axes = {"x": ("slide", [1, 0, 0]), "y": ("slide", [0, 1, 0]), "yaw": ("hinge", [0, 0, 1])}
        for dof in DOFS:
            kind, axis = axes[dof]
            if g.actuation == "base":
                body.add("joint", name=f"{name}_{dof}", type=kind, axis=axis,
                         damping=g.damping if dof != "yaw" else 0.0)
                continue
            limit = g.torque_limit if dof == "yaw" else g.force_limit
            body.add("joint", name=f"{name}_{dof}", type=kind, axis=axis,
                     actuatorfrcrange=[-limit, limit])
    if g.actuation == "base":
        _base_body(body, spec, name)
        _base_motors(root, spec, name)
    if g.actuation == "position":
        for dof in DOFS:  # a servo on its own integral of the commanded velocity (activation)
            kp = g.kp * (g.inertia / g.mass if dof == "yaw" else 1.0)
            root.actuator.add("general", name=f"{name}_{dof}_pos", joint=f"{name}_{dof}", dyntype="integrator",
                              dynprm=[1, 0, 0], gaintype="fixed", gainprm=[kp, 0, 0], biastype="affine",
                              biasprm=[0, -kp, 0], actearly="true")
        for dof in DOFS:
            inertia = g.inertia if dof == "yaw" else g.mass
            kp = g.kp * (g.inertia / g.mass if dof == "yaw" else 1.0)
            kv = 2.0 * g.damping_ratio * math.sqrt(kp * inertia)
            root.actuator.add("velocity", name=f"{name}_{dof}_vel", joint=f"{name}_{dof}", kv=kv)
    return body


def _base_body(body, spec: SceneSpec, name: str) -> None:
    """The body disc ``<name>_body`` of an actuated base on ``body`` (a unicycle's axle): an
    invisible upright cylinder of radius ``grippers.body_radius`` (None: GripperSpec.SIZE, the
    palm's), as high as the object's tube, massless (the base's inertia is its own), colliding
    with the obstacles and the other bases' discs only (:data:`BASE_BITS`), its contacts as
    stiff as the obstacles'."""
    g = spec.grippers
    radius = g.body_radius if g.body_radius is not None else g.SIZE
    body.add("geom", name=f"{name}_body", type="cylinder", size=[radius, spec.object.radius], mass=0, group=3,
             contype=BASE_BITS[0], conaffinity=BASE_BITS[1], condim=3, solref=[2.0 * spec.dt, 1.0],
             solimp=list(CONTACT_SOLIMP), rgba=[0, 0, 0, 0])


def _base_motors(root, spec: SceneSpec, name: str) -> None:
    """The motors ``<name>_<dof>_motor`` of an actuated base (x, y, yaw, in that order).

    The slides: velocity tracking, force m k_v (ctrl - v), ctrl the commanded velocity (a
    velocity actuator, kv = m k_v), or, without a tracking gain, force m ctrl, ctrl the
    commanded acceleration; either within m max_accel per axis. The hinge tracks the commanded
    turn rate with torque I (ctrl - omega) / dt within max_torque (under the discrete
    integrator, implicit in the actuator's gain: the turn-rate error halves every step).
    """
    g = spec.grippers
    force = None if g.max_accel is None else g.mass * g.max_accel
    for dof in DOFS[:2]:
        limits = {} if force is None else {"forcerange": [-force, force], "forcelimited": "true"}
        if g.tracking_gain is None:
            root.actuator.add("general", name=f"{name}_{dof}_motor", joint=f"{name}_{dof}", gainprm=[g.mass, 0, 0],
                              **limits)
        else:
            root.actuator.add("velocity", name=f"{name}_{dof}_motor", joint=f"{name}_{dof}",
                              kv=g.mass * g.tracking_gain, **limits)
    limits = {} if g.max_torque is None else {"forcerange": [-g.max_torque, g.max_torque], "forcelimited": "true"}
    root.actuator.add("velocity", name=f"{name}_yaw_motor", joint=f"{name}_yaw", kv=g.inertia / spec.dt, **limits)


def _unicycle(root, spec: SceneSpec, name: str, pos: np.ndarray):
    """A unicycle base ``<name>_axle`` (mass m on slides x, y and the hinge ``<name>_heading``,
    at rest heading along +x, ``offset`` behind ``pos``) carrying the gripper ``name`` at
    ``pos`` on a wrist hinge ``<name>_yaw`` (mass m WRIST_MASS). Motors, in this order:
    ``<name>_forward_motor`` (a velocity servo along the heading, gain M / dt, M the base's
    and the wrist's mass), ``_lateral_motor`` (the nonholonomic constraint: a damper across the
    heading, gain M LATERAL / dt, held at zero), ``_heading_motor`` and ``_yaw_motor``
    (turn-rate servos, gain I / dt, I the inertia they turn): a free base's forward speed error
    halves every step (implicit under the discrete integrator), its turn rates' about so."""
    g = spec.grippers
    axle = root.worldbody.add("body", name=f"{name}_axle", pos=pos - np.array([g.offset, 0.0, 0.0]))
    axle.add("inertial", pos=[0, 0, 0], mass=g.mass, diaginertia=[g.inertia] * 3)
    for dof, kind, axis in (("x", "slide", [1, 0, 0]), ("y", "slide", [0, 1, 0]), ("heading", "hinge", [0, 0, 1])):
        axle.add("joint", name=f"{name}_{dof}", type=kind, axis=axis)
    axle.add("site", name=f"{name}_axle", size=[0.001], group=5)
    _base_body(axle, spec, name)
    body = axle.add("body", name=name, pos=[g.offset, 0.0, 0.0])
    body.add("inertial", pos=[0, 0, 0], mass=WRIST_MASS * g.mass, diaginertia=[WRIST_MASS * g.inertia] * 3)
    body.add("joint", name=f"{name}_yaw", type="hinge", axis=[0, 0, 1])
    h, mass = spec.dt, (1.0 + WRIST_MASS) * g.mass  # the base carries its wrist
    turning = g.inertia + WRIST_MASS * (g.inertia + g.mass * g.offset**2)  # about the axle
    for dof, gear, kv in (("forward", [1, 0, 0, 0, 0, 0], mass / h),
                          ("lateral", [0, 1, 0, 0, 0, 0], LATERAL * mass / h)):
        root.actuator.add("velocity", name=f"{name}_{dof}_motor", site=f"{name}_axle", gear=gear, kv=kv)
    root.actuator.add("velocity", name=f"{name}_heading_motor", joint=f"{name}_heading", kv=turning / h)
    root.actuator.add("velocity", name=f"{name}_yaw_motor", joint=f"{name}_yaw", kv=WRIST_MASS * g.inertia / h)
    return body


def _spatial_gripper(root, spec: SceneSpec, i: int, pos: np.ndarray):
    """3D gripper i at ``pos``, world-aligned: a mocap body, or a free body (gravity
    compensated) pulled toward its own mocap target ``gripper_<i>_target`` by six Cartesian
    servos ``gripper_<i>_<axis>`` (site transmission from its site to the target's site, the
    ``refsite``: the length is the offset (x, y, z) and the rotation vector (rx, ry, rz) of the
    gripper in the target's frame). Each servo's force is kv (ctrl - velocity) - kp length,
    ctrl the commanded velocity along its axis, within the force (torque) limit."""
    g = spec.grippers
    name = gripper(i)
    if g.actuation == "mocap":
        return root.worldbody.add("body", name=name, mocap=True, pos=pos)
    target = root.worldbody.add("body", name=target_body(i), mocap=True, pos=pos)
    target.add("site", name=target_body(i), size=[0.001], group=5)
    body = root.worldbody.add("body", name=name, pos=pos, gravcomp=1)
    body.add("freejoint", name=name)
    body.add("inertial", pos=[0, 0, 0], mass=g.mass, diaginertia=[g.inertia] * 3)
    body.add("site", name=name, size=[0.001], group=5)
    for k, axis in enumerate(AXES):
        rotational = k >= 3
        inertia = g.inertia if rotational else g.mass
        kp = g.kp * (g.inertia / g.mass if rotational else 1.0)
        kv = 2.0 * g.damping_ratio * math.sqrt(kp * inertia)
        limit = g.torque_limit if rotational else g.force_limit
        root.actuator.add("general", name=f"{name}_{axis}", site=name, refsite=target_body(i),
                          gear=np.eye(6)[k].tolist(), gaintype="fixed", gainprm=[kv, 0, 0],
                          biastype="affine", biasprm=[0, -kp, -kv], forcerange=[-limit, limit])
    return body


def look(body, i: int, theta0: float) -> None:
    """The visual gripper (:data:`LOOK`) on ``body``: a frame body ``gripper_<i>_look`` turned
    by ``theta0`` about z, so that its jaws lie along the held edge."""
    frame = body.add("body", name=f"{gripper(i)}_look", euler=[0, 0, theta0])
    for name, kind, size, pos, material in LOOK:
        frame.add("geom", name=f"{gripper(i)}_{name}", type=kind, size=list(size), pos=list(pos),
                  material=material, contype=0, conaffinity=0, mass=0, group=1)


def _jaw_pads(body, spec: SceneSpec, i: int, theta0: float, side: float) -> None:
    """Two colliding boxes beside gripper i's clamped edge, in the gripper's frame (the edge
    runs from its origin along ``side`` * its rest tangent, angle ``theta0``)."""
    obj = spec.object
    half_len, r = obj.spacing / 2, obj.radius
    offset = r * (1.0 + JAW_CLEARANCE + JAW_HALF)
    c, s = math.cos(theta0), math.sin(theta0)
    for k, sign in enumerate((1.0, -1.0)):
        x = side * half_len * c - sign * offset * s  # along the edge, then across it
        y = side * half_len * s + sign * offset * c
        body.add("geom", name=pad(i, k), type="box", pos=[x, y, 0.0],
                 euler=[0, 0, theta0], size=[half_len, JAW_HALF * r, r], group=3, mass=0,
                 contype=JAW_BITS[0], conaffinity=JAW_BITS[1], rgba=[0, 0, 0, 0])


def _twist_joints(vertices: int) -> list[str]:
    """Names of the per-edge twist hinges MuJoCo 4 creates for an open rod of V vertices."""
    return [f"{OBJECT}_twist_{k}" for k in range(vertices - 2)] + [f"{OBJECT}_twist"]
