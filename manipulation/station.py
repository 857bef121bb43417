"""Build the Drake diagram for one trial: plant, scene graph, arm control, food, camera.

``build_station(scene, food, X_PO)`` returns a :class:`Station` (the diagram plus handles).
Frames: W world, P plate, O food body, E arm end effector, F fork mount, T tine tip,
C camera.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    Box,
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    IllustrationProperties,
    MakeRenderEngineVtk,
    PerceptionProperties,
    ProximityProperties,
    RenderCameraCore,
    RenderEngineVtkParams,
    Rgba,
    Role,
    RoleAssign,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import LoadModelDirectivesFromString, ProcessModelDirectives
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from manipulation.adhesion import (
    SUPPORT_WET_FRACTION,
    AdhesionConfig,
    FaceSamples,
    FilmSupport,
    WetAdhesion,
)
from manipulation.arm import ArmConfig, ArmDrive
from manipulation.assets import make_parser
from manipulation.backing import Backing, CompliantSupport
from manipulation.camera import require_camera
from manipulation.errors import ConfigError
from manipulation.foods import FoodInstance
from manipulation.scene_spec import PLATE_WELL_RADIUS_M, SceneSpec, food_surface_height_m
from manipulation.skewer import SkewerConfig, SkewerModel
from manipulation.well_plane import add_well_plane, exclude_food_from_well, filter_well_plane

RENDERER = "vtk"


@dataclass(frozen=True)
class CameraConfig:
    """The wrist RGB-D camera, mounted on the hand like the real robot's.

    It sits 6 cm beside the fork (on the fork's +y side, in frame E) and 3 cm back, tilted
    so that its optical axis meets the fork's axis 12 cm beyond the tine tip: from the
    ready/pre-grasp pose it looks at the food under the fork. 144 x 144 pixels (SPANet's
    crop size) over a 30 degree field of view: a ~14 cm square of plate at that distance.
    """

    width: int = 144
    height: int = 144
    fov_y_deg: float = 30.0
    p_EC: tuple[float, float, float] = (0.0, 0.06, 0.03)
    look_at_E: tuple[float, float, float] = (0.0, 0.0, 0.285)
    depth_range_m: tuple[float, float] = (0.05, 1.0)


@dataclass(frozen=True)
class StationOptions:
    """What to add besides the physics."""

    arm: ArmConfig = ArmConfig()
    camera: CameraConfig | None = CameraConfig()
    skewer: SkewerConfig | None = SkewerConfig()  # None: plain contact, no piercing
    adhesion: AdhesionConfig | None = AdhesionConfig()  # None: no juice film on the plate
    food_resolution_hint_m: float | None = None  # None: from the food's size (see below)


@dataclass
class Station:
    """A built diagram and the handles a trial needs."""

    diagram: object
    plant: object
    scene_graph: object
    scene: SceneSpec
    food: FoodInstance
    X_WO_initial: RigidTransform
    arm_instance: object
    food_body: object
    arm: ArmDrive
    camera: RgbdSensor | None
    options: StationOptions
    skewer: SkewerModel | None = None
    adhesion: WetAdhesion | None = None
    handles: dict = field(default_factory=dict)

    def tine_tip_frame(self):
        """The fork's tine-tip frame T."""
        return self.plant.GetFrameByName("tine_tip")

    def support_geometry_ids(self) -> frozenset:
        """The collision geometries of what the food rests on or against: the plate's body
        (its well and rim) and the lettuce bed's, where there is one."""
        plant = self.plant
        bodies = [_frame(plant, self.scene.plate_frame).body()]
        if plant.HasBodyNamed("bed"):
            bodies.append(plant.GetBodyByName("bed"))
        return frozenset(g for b in bodies for g in plant.GetCollisionGeometriesForBody(b))

    def support_height_m(self) -> float:
        """Height (W) of the surface the food rests on: the plate's well or the bed's top."""
        X_WP = _frame(self.plant, self.scene.plate_frame).CalcPoseInWorld(
            self.plant.CreateDefaultContext()
        )
        return float(X_WP.translation()[2] + food_surface_height_m(self.scene))

    def create_context(self, render: bool = True):
        """A fresh diagram context at the default state (arm at ready, food at X_WO).

        ``render=False`` gives a context without the camera's render engine: it cannot
        render, SceneGraph does not move an engine's geometry at every contact query
        (+25-35% of a trial's simulation on a camera station), and it is made without
        cloning an engine (~1 ms against ~18 ms: the first such context hands the model's
        engine to the kept render context, :meth:`render_context`, and removes it from the
        model). ``render=True`` on a camera station gives one with an engine: the model's
        (cloned) while the model still has it, else a new one added to the context, whose
        images may differ from the kept context's by a few pixels where two surfaces meet
        at one depth (draw order). Physics is the same either way.
        """
        if not render:
            self._hand_over_renderer()
        context = self.diagram.CreateDefaultContext()
        if render and self.camera is not None:
            sg_context = self.scene_graph.GetMyMutableContextFromRoot(context)
            if not self.scene_graph.HasRenderer(sg_context, RENDERER):
                self.scene_graph.AddRenderer(sg_context, RENDERER, _render_engine())
        # The food's mass is a context parameter: a reused station (load_food) sets it here.
        pc = self.plant.GetMyMutableContextFromRoot(context)
        self.food_body.SetSpatialInertiaInBodyFrame(pc, self.handles["M_OOo_O"])
        if self.skewer is not None:
            self.skewer.reset(context)
        return context

    def _hand_over_renderer(self) -> None:
        """Make the kept render context (it clones the model's render engine), then remove
        the engine from SceneGraph's model, so that no later context clones it. Once per
        camera station; a no-op without a camera."""
        if self.camera is None or "render_context" in self.handles:
            return
        self.handles["render_context"] = self.diagram.CreateDefaultContext()
        self.scene_graph.RemoveRenderer(RENDERER)

    def render_context(self):
        """The station's kept context to render on, at the default state with the loaded
        piece's visual (the station needs a camera).

        One context per station, made on first use (or by the station's first context
        without a renderer, :meth:`create_context`), the only one that clones the model's
        render engine: a new context would clone it and pay its first render (~110 ms an
        observation, against ~18 ms here). Its copy of the geometry does not follow
        :meth:`load_food`'s model changes, so the food's visual shape and perception role
        are set on it at every call; the food is then always the last geometry the engine
        draws, whatever it drew before. Rendered first
        after each load, it gives a freshly built station's images bit for bit, but where
        two surfaces meet at one depth (a leaf lying in the lettuce bed), whose pixel wins
        follows the draw order (docs/benchmarks.md, "The kept render context, adopted").
        For rendering only: its collision geometry and the food's mass stay those of the
        first piece.
        """
        require_camera(self)
        self._hand_over_renderer()
        context = self.handles["render_context"]
        scene_graph, plant = self.scene_graph, self.plant
        sg_context = scene_graph.GetMyMutableContextFromRoot(context)
        source = plant.get_source_id()
        visual = plant.GetVisualGeometriesForBody(self.food_body)[0]
        perception = scene_graph.model_inspector().GetPerceptionProperties(visual)
        scene_graph.ChangeShape(sg_context, source, visual, self.food.shape_geometry())
        scene_graph.RemoveRole(sg_context, source, visual, Role.kPerception)
        scene_graph.AssignRole(
            sg_context, source, visual, PerceptionProperties(perception), RoleAssign.kNew
        )
        plant.SetDefaultContext(plant.GetMyMutableContextFromRoot(context))
        return context

    def load_food(self, food: FoodInstance, X_PO: RigidTransform) -> None:
        """Put another piece at X_PO in place of this station's food, as if built for it.

        The food body stays; SceneGraph's model gets the piece's shape, contact properties
        and colour (its hydroelastic mesh is made here, once), the plant its default pose,
        each new context its mass (:meth:`create_context`), the skewer model and the film
        their food. A trial on a reused station equals one on a fresh build bit for bit
        (tests/test_warm.py). Only a station with a film takes a wet piece and vice versa.
        """
        wet = food.wet_fraction > 0.0
        if self.options.adhesion is not None and wet != (self.adhesion is not None):
            raise ValueError(
                f"station built {'with' if self.adhesion else 'without'} a juice film cannot "
                f"take {food.name} (wet_fraction {food.wet_fraction:g}): build another"
            )
        scene_graph, plant = self.scene_graph, self.plant
        source = plant.get_source_id()
        inspector = scene_graph.model_inspector()
        shape = food.shape_geometry()
        collision = plant.GetCollisionGeometriesForBody(self.food_body)[0]
        visual = plant.GetVisualGeometriesForBody(self.food_body)[0]
        proximity = _food_proximity(food, self.options, self.scene)
        # Drake remakes the hydroelastic field at each of the two calls, and a floret's shape
        # must never meet a margin (_food_proximity): a piece without a margin takes its
        # properties before its shape, a piece with one its shape before its properties.
        if proximity.HasProperty("hydroelastic", "margin"):
            scene_graph.ChangeShape(source, collision, shape)
            scene_graph.AssignRole(source, collision, proximity, RoleAssign.kReplace)
        else:
            scene_graph.AssignRole(source, collision, proximity, RoleAssign.kReplace)
            scene_graph.ChangeShape(source, collision, shape)
        scene_graph.ChangeShape(source, visual, shape)
        # A replaced proximity role loses its collision filters: the food meets the well's
        # plane again, not the well.
        exclude_food_from_well(scene_graph, self.handles["well_plane"], [collision])
        diffuse = Rgba(*food.color_rgba)
        illustration = IllustrationProperties(inspector.GetIllustrationProperties(visual))
        illustration.UpdateProperty("phong", "diffuse", diffuse)
        perception = PerceptionProperties(inspector.GetPerceptionProperties(visual))
        perception.UpdateProperty("phong", "diffuse", diffuse)
        # Removed and assigned anew: perception has no kReplace, and replacing illustration
        # warns about visualizers (a kept station has none).
        roles = ((Role.kIllustration, illustration), (Role.kPerception, perception))
        for role, properties in roles:
            scene_graph.RemoveRole(source, visual, role)
            scene_graph.AssignRole(source, visual, properties, RoleAssign.kNew)
        X_WO = self.handles["X_WP"] @ X_PO
        plant.SetDefaultFloatingBaseBodyPose(self.food_body, X_WO)
        self.handles["M_OOo_O"] = food.spatial_inertia()
        self.food, self.X_WO_initial = food, X_WO
        self.arm.hold(self.options.arm.ready_positions)
        if self.skewer is not None:
            self.skewer.set_food(food)
        if self.adhesion is not None:
            self.adhesion.set_food(*_film_inputs(food, self.options.adhesion))


def _rotation_looking_at(p_EC: np.ndarray, p_Etarget: np.ndarray):
    """R_EC for a camera at p_EC whose +z (optical axis) points at p_Etarget, +y roughly -z_E."""
    z = p_Etarget - p_EC
    z = z / np.linalg.norm(z)
    x = np.cross(np.array([0.0, 1.0, 0.0]), z)
    if np.linalg.norm(x) < 1e-9:
        x = np.array([1.0, 0.0, 0.0])
    x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    return RotationMatrix(np.column_stack([x, y, z]))


def default_resolution_hint(food: FoodInstance) -> float:
    """Tetrahedral mesh size for the food's compliant geometry.

    The food's mesh dominates the cost of contact (stack-notes: 2 mm hint RTF 0.11, 8 mm
    RTF 0.9 for tines in a food). A fifth of the food's smallest dimension, clamped to
    [4, 6] mm: coarser meshes let round foods roll, finer ones cost time. Boxes and
    convex shapes ignore the hint (Drake meshes them from their medial axis/centroid).
    """
    dims = food.dims_m
    if food.shape == "ellipsoid":
        size = 2 * min(dims)
    elif food.shape in ("cylinder", "rod"):
        size = min(2 * dims[0], dims[1])
    else:
        size = min(dims)
    return float(np.clip(0.2 * size, 0.004, 0.006))


def _compliant_properties(
    modulus: float,
    hint: float,
    friction_drake: float,
    dissipation: float,
    relaxation: float,
    margin: float,
) -> ProximityProperties:
    props = ProximityProperties()
    AddCompliantHydroelasticProperties(hint, modulus, props)
    if margin > 0.0:
        props.AddProperty("hydroelastic", "margin", margin)
    AddContactMaterial(dissipation, None, CoulombFriction(friction_drake, friction_drake), props)
    # SAP reads a linear relaxation time instead of Hunt-Crossley dissipation (lagged and
    # similar read the latter); see relaxation_time_s in models/foods.yaml.
    props.AddProperty("material", "relaxation_time", relaxation)
    return props


def _food_proximity(
    food: FoodInstance, options: StationOptions, scene: SceneSpec
) -> ProximityProperties:
    """The food's compliant-hydroelastic contact properties in ``scene``.

    A floret (shape ``mesh``) gets no hydroelastic margin: Drake cannot inflate its
    pressure field ("A mesh field element was degenerate", at any margin from 1e-6 to
    1e-4 m, Drake 1.51). Florets carry no juice film and rest on their bumps, and none of
    their trials fell through the plate without it (docs/benchmarks.md, "Hydroelastic
    margin")."""
    margin = 0.0 if food.shape == "mesh" else scene.plant.hydroelastic_margin
    return _compliant_properties(
        food.contact_modulus_pa,
        options.food_resolution_hint_m or default_resolution_hint(food),
        food.drake_friction,
        food.dissipation_s,
        food.relaxation_time_s,
        margin,
    )


def _add_food(plant, food: FoodInstance, options: StationOptions, scene: SceneSpec):
    instance = plant.AddModelInstance("food")
    body = plant.AddRigidBody("food", instance, food.spatial_inertia())
    shape = food.shape_geometry()
    props = _food_proximity(food, options, scene)
    plant.RegisterCollisionGeometry(body, RigidTransform(), shape, "food", props)
    plant.RegisterVisualGeometry(
        body, RigidTransform(), shape, "food_visual", np.array(food.color_rgba)
    )
    return body


def _add_bed(plant, scene: SceneSpec, plate_frame):
    bed = scene.bed
    instance = plant.AddModelInstance("bed")
    body = plant.AddRigidBody("bed", instance)
    shape = Box(*bed.size_m)
    friction = bed.friction / (2.0 - bed.friction)  # same convention as foods.yaml
    props = _compliant_properties(
        bed.hydroelastic_modulus_pa,
        0.01,
        friction,
        bed.dissipation_s,
        bed.relaxation_time_s,
        scene.plant.hydroelastic_margin,
    )
    X_BG = RigidTransform([0.0, 0.0, bed.size_m[2] / 2])
    plant.RegisterCollisionGeometry(body, X_BG, shape, "bed", props)
    plant.RegisterVisualGeometry(body, X_BG, shape, "bed_visual", np.array(bed.color_rgba))
    plant.WeldFrames(plate_frame, body.body_frame(), RigidTransform())
    return body


def _frame(plant, scoped_name: str):
    """A frame by its scoped name ``model::frame`` (or a plain unique frame name)."""
    model, _, name = scoped_name.rpartition("::")
    try:
        if model:
            return plant.GetFrameByName(name, plant.GetModelInstanceByName(model))
        return plant.GetFrameByName(name)
    except RuntimeError:
        raise ConfigError(
            "bitesim.plate_frame", scoped_name, "a frame of the scene's models"
        ) from None


def _render_engine():
    """The wrist camera's render engine (VTK, default parameters)."""
    return MakeRenderEngineVtk(RenderEngineVtkParams())


def _add_camera(builder, plant, scene_graph, arm_instance, cam: CameraConfig):
    scene_graph.AddRenderer(RENDERER, _render_engine())
    ee = plant.GetFrameByName("end_effector", arm_instance)
    X_HE = ee.GetFixedPoseInBodyFrame()
    p_EC = np.array(cam.p_EC)
    X_EC = RigidTransform(_rotation_looking_at(p_EC, np.array(cam.look_at_E)), p_EC)
    core = RenderCameraCore(
        RENDERER,
        CameraInfo(cam.width, cam.height, math.radians(cam.fov_y_deg)),
        ClippingRange(0.01, 3.0),
        RigidTransform(),
    )
    color = ColorRenderCamera(core, False)
    depth = DepthRenderCamera(core, DepthRange(*cam.depth_range_m))
    parent_id = plant.GetBodyFrameIdOrThrow(ee.body().index())
    sensor = builder.AddSystem(RgbdSensor(parent_id, X_HE @ X_EC, color, depth))
    sensor.set_name("wrist_camera")
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return sensor


def build_station(
    scene: SceneSpec,
    food: FoodInstance,
    X_PO: RigidTransform,
    options: StationOptions = StationOptions(),
    decorate: Callable | None = None,
) -> Station:
    """Build the diagram for ``food`` at pose X_PO (plate frame) in ``scene``.

    ``decorate(builder, plant, scene_graph)``, if given, adds systems of its own before the
    diagram is built (a replay's visualizers: manipulation/replay.py).
    """
    builder = DiagramBuilder()
    plant_config = MultibodyPlantConfig(
        time_step=scene.plant.time_step,
        contact_model=scene.plant.contact_model,
        discrete_contact_approximation=scene.plant.discrete_contact_approximation,
        sap_near_rigid_threshold=scene.plant.sap_near_rigid_threshold,
    )
    plant, scene_graph = AddMultibodyPlant(plant_config, builder)
    directives = LoadModelDirectivesFromString(scene.directives_yaml)
    try:
        ProcessModelDirectives(directives, make_parser(plant))
    except RuntimeError as err:  # a user's scene or model file Drake cannot load
        text = str(err).strip()
        first = text.splitlines()[0][:200] if text else type(err).__name__
        where = f"scene {scene.name}: model directives"
        raise ConfigError(where, "(not loadable)", f"models Drake loads; {first}") from None
    arm_cfg = options.arm
    if not plant.HasModelInstanceNamed(arm_cfg.model_instance):
        raise ConfigError("arm.model_instance", arm_cfg.model_instance, "a model in the scene")
    arm = plant.GetModelInstanceByName(arm_cfg.model_instance)
    plate_frame = _frame(plant, scene.plate_frame)
    food_body = _add_food(plant, food, options, scene)
    well_plane = add_well_plane(plant, scene_graph, plate_frame)
    if scene.bed is not None:
        _add_bed(plant, scene, plate_frame)
    joints = [
        plant.get_joint(j)
        for j in plant.GetJointIndices(arm)
        if plant.get_joint(j).num_velocities() == 1
    ]
    for joint, q0 in zip(joints, arm_cfg.ready_positions, strict=True):
        joint.set_default_angle(q0)
    for k, index in enumerate(_actuator_indices(plant, arm)):
        plant.get_joint_actuator(index).set_controller_gains(
            PdControllerGains(p=arm_cfg.kp[k], d=arm_cfg.kd[k])
        )
    skewer = None
    if options.skewer is not None:
        fork_body = plant.GetBodyByName("fork_mount")
        skewer = SkewerModel.add_to_plant(
            plant, scene_graph, fork_body, food_body, food, options.skewer
        )
    plant.Finalize()
    filter_well_plane(scene_graph, well_plane, plant.GetCollisionGeometriesForBody(food_body))
    X_WP = plate_frame.CalcPoseInWorld(plant.CreateDefaultContext())
    X_WO = X_WP @ X_PO
    plant.SetDefaultFloatingBaseBodyPose(food_body, X_WO)
    if skewer is not None:
        skewer.backing = _backing(scene, X_WP)

    adhesion = None
    if options.adhesion is not None:
        adhesion = _add_adhesion(builder, plant, food_body, food, scene, X_WP, options.adhesion)

    drive = ArmDrive(builder, plant, arm, arm_cfg.ready_positions)

    camera = None
    if options.camera is not None:
        camera = _add_camera(builder, plant, scene_graph, arm, options.camera)

    if decorate is not None:
        decorate(builder, plant, scene_graph)
    diagram = builder.Build()
    diagram.set_name(f"bitesim_{scene.name}_{food.name}")
    return Station(
        diagram=diagram,
        plant=plant,
        scene_graph=scene_graph,
        scene=scene,
        food=food,
        X_WO_initial=X_WO,
        arm_instance=arm,
        food_body=food_body,
        arm=drive,
        camera=camera,
        options=options,
        skewer=skewer,
        adhesion=adhesion,
        handles={
            "X_WP": X_WP,
            "M_OOo_O": food_body.default_spatial_inertia(),
            "well_plane": well_plane,
        },
    )


def _backing(scene: SceneSpec, X_WP: RigidTransform) -> Backing:
    """What the food lies on: the lettuce bed where there is one, the rigid plate elsewhere."""
    compliant = ()
    if scene.bed is not None:
        height, half_size = _bed_top(scene)
        compliant = (CompliantSupport(height, half_size, scene.bed.hydroelastic_modulus_pa),)
    return Backing(X_WP.rotation().matrix(), X_WP.translation(), compliant)


def _bed_top(scene: SceneSpec) -> tuple[float, tuple[float, float]]:
    """The bed's top face: its height above the plate frame P and its half sizes in P."""
    x, y, z = scene.bed.size_m
    return z, (x / 2, y / 2)


def _add_adhesion(builder, plant, food_body, food, scene, X_WP, config):
    """The juice film between the food and the surfaces it can rest on (the plate's well;
    the lettuce bed, where there is one); None if the food is dry."""
    if food.wet_fraction <= 0.0:
        return None
    supports = [FilmSupport(0.0, SUPPORT_WET_FRACTION["plate"], radius_m=PLATE_WELL_RADIUS_M)]
    if scene.bed is not None:
        height, half_size = _bed_top(scene)
        supports.append(FilmSupport(height, SUPPORT_WET_FRACTION["bed"], half_size_m=half_size))
    face, fraction, reach = _film_inputs(food, config)
    system = builder.AddSystem(
        WetAdhesion(plant, food_body, face, X_WP, supports, fraction, reach, config)
    )
    system.set_name("wet_adhesion")
    builder.Connect(
        plant.get_state_output_port(food_body.model_instance()), system.get_input_port(0)
    )
    builder.Connect(system.get_output_port(0), plant.get_applied_spatial_force_input_port())
    return system


def _film_inputs(food: FoodInstance, config: AdhesionConfig):
    """(surface samples, wetted fraction, reach) of the film on this piece."""
    face = FaceSamples.of_convex(food.surface_points(), config.sample_spacing_m)
    reach = config.reach_m(food.min_extent_m(), food.hydroelastic_modulus_pa)
    return face, food.wet_fraction, reach


def _actuator_indices(plant, instance) -> list:
    return [
        plant.get_joint_actuator(a).index()
        for a in plant.GetJointActuatorIndices()
        if plant.get_joint_actuator(a).model_instance() == instance
    ]
