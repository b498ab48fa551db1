"""The ROS 2 messages the live nodes exchange, as cyclonedds IDL structs under ROS 2's DDS
type names (``pkg::msg::dds_::Type_``), field for field in the order of the ROS 2
definitions (Humble; Jazzy differs in ``sensor_msgs/msg/Range`` only, which gained
``variance``).

Every struct is final (plain CDR, XCDR1, as ROS 2's RMWs write), keyless, and built from the
message dicts of :mod:`arbiter_ros2.messages` by :func:`to_struct`.
"""
from dataclasses import dataclass, field, fields, is_dataclass
from typing import Any

from cyclonedds.idl import IdlStruct, make_idl_struct
from cyclonedds.idl.types import array, float32, float64, int32, sequence, uint8, uint32

#: The distributions whose message layouts are defined here.
DISTROS = ("humble", "jazzy")
#: The simulated time topic's type (``/clock``).
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"


def dds_name(ros_type: str) -> str:
    """``pkg/msg/Type`` as ROS 2 names it on DDS: ``pkg::msg::dds_::Type_``."""
    pkg, kind, name = ros_type.split("/")
    return f"{pkg}::{kind}::dds_::{name}_"


def ros_name(dds_type: str) -> str:
    """The inverse of :func:`dds_name` (a name that is not ROS 2's is returned unchanged)."""
    parts = dds_type.split("::")
    if len(parts) == 4 and parts[2] == "dds_" and parts[3].endswith("_"):
        return f"{parts[0]}/{parts[1]}/{parts[3][:-1]}"
    return dds_type


def _ros(ros_type: str) -> dict:
    return {"typename": dds_name(ros_type)}


@dataclass
class Time(IdlStruct, **_ros("builtin_interfaces/msg/Time")):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Duration(IdlStruct, **_ros("builtin_interfaces/msg/Duration")):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, **_ros("std_msgs/msg/Header")):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class String(IdlStruct, **_ros("std_msgs/msg/String")):
    data: str = ""


@dataclass
class ColorRGBA(IdlStruct, **_ros("std_msgs/msg/ColorRGBA")):
    r: float32 = 0.0
    g: float32 = 0.0
    b: float32 = 0.0
    a: float32 = 0.0


@dataclass
class Vector3(IdlStruct, **_ros("geometry_msgs/msg/Vector3")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Point(IdlStruct, **_ros("geometry_msgs/msg/Point")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, **_ros("geometry_msgs/msg/Quaternion")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Pose(IdlStruct, **_ros("geometry_msgs/msg/Pose")):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class Twist(IdlStruct, **_ros("geometry_msgs/msg/Twist")):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class PoseWithCovariance(IdlStruct, **_ros("geometry_msgs/msg/PoseWithCovariance")):
    pose: Pose = field(default_factory=Pose)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class TwistWithCovariance(IdlStruct, **_ros("geometry_msgs/msg/TwistWithCovariance")):
    twist: Twist = field(default_factory=Twist)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Transform(IdlStruct, **_ros("geometry_msgs/msg/Transform")):
    translation: Vector3 = field(default_factory=Vector3)
    rotation: Quaternion = field(default_factory=Quaternion)


@dataclass
class TransformStamped(IdlStruct, **_ros("geometry_msgs/msg/TransformStamped")):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    transform: Transform = field(default_factory=Transform)


@dataclass
class TFMessage(IdlStruct, **_ros("tf2_msgs/msg/TFMessage")):
    transforms: sequence[TransformStamped] = field(default_factory=list)


@dataclass
class Odometry(IdlStruct, **_ros("nav_msgs/msg/Odometry")):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@dataclass
class LaserScan(IdlStruct, **_ros("sensor_msgs/msg/LaserScan")):
    header: Header = field(default_factory=Header)
    angle_min: float32 = 0.0
    angle_max: float32 = 0.0
    angle_increment: float32 = 0.0
    time_increment: float32 = 0.0
    scan_time: float32 = 0.0
    range_min: float32 = 0.0
    range_max: float32 = 0.0
    ranges: sequence[float32] = field(default_factory=list)
    intensities: sequence[float32] = field(default_factory=list)


@dataclass
class Range(IdlStruct, **_ros("sensor_msgs/msg/Range")):
    """Humble's layout."""

    header: Header = field(default_factory=Header)
    radiation_type: uint8 = 0
    field_of_view: float32 = 0.0
    min_range: float32 = 0.0
    max_range: float32 = 0.0
    range: float32 = 0.0


def extended(base: type, ros_type: str, name: str, **more: tuple[Any, Any]) -> type:
    """``base`` with the fields ``more`` (name: (type, default)) after its own: a later
    distribution's layout of the same message, under the same type name."""
    own = {f.name: base.__annotations__[f.name] for f in fields(base)}
    cls = make_idl_struct(name, dds_name(ros_type), {**own, **{k: t for k, (t, _) in more.items()}},
                          dataclassify=False)
    for f in fields(base):
        setattr(cls, f.name, field(default=f.default, default_factory=f.default_factory))
    for k, (_, default) in more.items():
        setattr(cls, k, default)
    cls.__doc__ = f"{base.__name__} and {', '.join(more)}."
    return dataclass(cls)


#: Jazzy's layout of sensor_msgs/msg/Range: Humble's and ``variance``.
RangeJazzy = extended(Range, "sensor_msgs/msg/Range", "RangeJazzy", variance=(float32, 0.0))


@dataclass
class CompressedImage(IdlStruct, **_ros("sensor_msgs/msg/CompressedImage")):
    header: Header = field(default_factory=Header)
    format: str = ""
    data: sequence[uint8] = field(default_factory=list)


@dataclass
class UVCoordinate(IdlStruct, **_ros("visualization_msgs/msg/UVCoordinate")):
    u: float32 = 0.0
    v: float32 = 0.0


@dataclass
class MeshFile(IdlStruct, **_ros("visualization_msgs/msg/MeshFile")):
    filename: str = ""
    data: sequence[uint8] = field(default_factory=list)


@dataclass
class Marker(IdlStruct, **_ros("visualization_msgs/msg/Marker")):
    header: Header = field(default_factory=Header)
    ns: str = ""
    id: int32 = 0
    type: int32 = 0
    action: int32 = 0
    pose: Pose = field(default_factory=Pose)
    scale: Vector3 = field(default_factory=Vector3)
    color: ColorRGBA = field(default_factory=ColorRGBA)
    lifetime: Duration = field(default_factory=Duration)
    frame_locked: bool = False
    points: sequence[Point] = field(default_factory=list)
    colors: sequence[ColorRGBA] = field(default_factory=list)
    texture_resource: str = ""
    texture: CompressedImage = field(default_factory=CompressedImage)
    uv_coordinates: sequence[UVCoordinate] = field(default_factory=list)
    text: str = ""
    mesh_resource: str = ""
    mesh_file: MeshFile = field(default_factory=MeshFile)
    mesh_use_embedded_materials: bool = False


@dataclass
class MarkerArray(IdlStruct, **_ros("visualization_msgs/msg/MarkerArray")):
    markers: sequence[Marker] = field(default_factory=list)


@dataclass
class Clock(IdlStruct, **_ros("rosgraph_msgs/msg/Clock")):
    clock: Time = field(default_factory=Time)


_COMMON = {ros_name(cls.__idl_typename__.replace(".", "::")): cls for cls in (
    Time, Duration, Header, String, ColorRGBA, Vector3, Point, Quaternion, Pose, Twist, PoseWithCovariance,
    TwistWithCovariance, Transform, TransformStamped, TFMessage, Odometry, LaserScan, CompressedImage,
    UVCoordinate, MeshFile, Marker, MarkerArray, Clock)}
#: ROS 2 type name -> struct, per distribution.
TYPES = {"humble": {**_COMMON, "sensor_msgs/msg/Range": Range},
         "jazzy": {**_COMMON, "sensor_msgs/msg/Range": RangeJazzy}}


def struct_type(ros_type: str, distro: str = "humble") -> type:
    """The struct of ``ros_type`` (``pkg/msg/Type``) in ``distro``'s layout."""
    return TYPES[distro][ros_type]


def to_struct(cls: type, value: Any) -> Any:
    """``value`` (a message dict, as :mod:`arbiter_ros2.messages` builds them) as an instance of
    the struct ``cls``; fields the dict leaves out keep their defaults."""
    kwargs = {}
    for f in fields(cls):
        if f.name not in value:
            continue
        v = value[f.name]
        kind = _field_struct(cls, f.name)
        if kind is not None:
            v = [to_struct(kind, x) for x in v] if isinstance(v, (list, tuple)) else to_struct(kind, v)
        elif isinstance(v, (bytes, bytearray)):
            v = list(v)
        kwargs[f.name] = v
    return cls(**kwargs)


def _field_struct(cls: type, name: str) -> type | None:
    """The struct type of field ``name`` of ``cls`` (or of its sequence's elements), else None."""
    hint = cls.__annotations__[name]
    for candidate in (hint, *getattr(hint, "__metadata__", ()), *getattr(hint, "__args__", ())):
        inner = getattr(candidate, "subtype", candidate)
        if isinstance(inner, type) and is_dataclass(inner):
            return inner
    return None
