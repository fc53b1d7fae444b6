"""The ROS 2 message definitions the run's MCAP log uses, those of ROS 2 Humble
(:data:`DISTRIBUTION`; its ``common_interfaces`` :data:`COMMON_INTERFACES`), each with its
dependencies in the concatenated form ``ros2 bag`` writes into an MCAP schema: the message's
own text, then for each type it uses a separator line and ``MSG: package/Type`` with its text.
The schema's name is ``package/msg/Type`` (:func:`schema_name`), and each channel carries the
``offered_qos_profiles`` ``ros2 bag record`` would (:func:`qos_profiles`).

No ROS installation is needed to write or read them (:mod:`polishbot.io.cdr` encodes the
messages). The tests decode every message of a run with rosbags' own typestore for Humble and
with Foxglove's TypeScript readers, not with these texts.
"""

from __future__ import annotations

__all__ = ["COMMON_INTERFACES", "DISTRIBUTION", "LATCHED", "definition", "qos_profiles", "schema_name"]

#: The ROS 2 distribution whose message definitions these are, and its common_interfaces: the
#: layouts of Humble's releases (from 4.2.0), as rosbags 0.11's ROS2_HUMBLE typestore holds them
#: (tests/io/test_ros2_conformance.py checks every text against it).
DISTRIBUTION = "humble"
COMMON_INTERFACES = "4.2.0"
#: The topics published once and kept for late subscribers (transient local, "latched").
LATCHED = frozenset({"/tf_static", "/robot_description", "/walls"})

_SEP = "=" * 80

#: Each message's own text, by type name.
_TEXT = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "builtin_interfaces/Duration": "int32 sec\nuint32 nanosec\n",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "std_msgs/String": "string data\n",
    "std_msgs/Float64": "float64 data\n",
    "std_msgs/ColorRGBA": "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    "geometry_msgs/Pose": "Point position\nQuaternion orientation\n",
    "geometry_msgs/Transform": "Vector3 translation\nQuaternion rotation\n",
    "geometry_msgs/TransformStamped": (
        "std_msgs/Header header\nstring child_frame_id\nTransform transform\n"
    ),
    "geometry_msgs/Wrench": "Vector3 force\nVector3 torque\n",
    "geometry_msgs/WrenchStamped": "std_msgs/Header header\nWrench wrench\n",
    "sensor_msgs/JointState": (
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n"
    ),
    "sensor_msgs/Range": (
        "uint8 ULTRASOUND=0\nuint8 INFRARED=1\nstd_msgs/Header header\nuint8 radiation_type\n"
        "float32 field_of_view\nfloat32 min_range\nfloat32 max_range\nfloat32 range\n"
    ),
    "tf2_msgs/TFMessage": "geometry_msgs/TransformStamped[] transforms\n",
    "visualization_msgs/Marker": (
        "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\n"
        "int32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\n"
        "int32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\n"
        "int32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n"
        "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n"
        "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n"
        "builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n"
        "std_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\n"
        "UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\nMeshFile mesh_file\n"
        "bool mesh_use_embedded_materials\n"
    ),
    "sensor_msgs/CompressedImage": "std_msgs/Header header\nstring format\nuint8[] data\n",
    "visualization_msgs/UVCoordinate": "float32 u\nfloat32 v\n",
    "visualization_msgs/MeshFile": "string filename\nuint8[] data\n",
    "visualization_msgs/MarkerArray": "Marker[] markers\n",
}

#: The types each message uses directly (a bare name is in the message's own package).
_USES = {
    "std_msgs/Header": ("builtin_interfaces/Time",),
    "geometry_msgs/Pose": ("geometry_msgs/Point", "geometry_msgs/Quaternion"),
    "geometry_msgs/Transform": ("geometry_msgs/Vector3", "geometry_msgs/Quaternion"),
    "geometry_msgs/TransformStamped": ("std_msgs/Header", "geometry_msgs/Transform"),
    "geometry_msgs/Wrench": ("geometry_msgs/Vector3",),
    "geometry_msgs/WrenchStamped": ("std_msgs/Header", "geometry_msgs/Wrench"),
    "sensor_msgs/JointState": ("std_msgs/Header",),
    "sensor_msgs/Range": ("std_msgs/Header",),
    "tf2_msgs/TFMessage": ("geometry_msgs/TransformStamped",),
    "visualization_msgs/Marker": (
        "std_msgs/Header",
        "geometry_msgs/Pose",
        "geometry_msgs/Vector3",
        "std_msgs/ColorRGBA",
        "builtin_interfaces/Duration",
        "geometry_msgs/Point",
        "sensor_msgs/CompressedImage",
        "visualization_msgs/UVCoordinate",
        "visualization_msgs/MeshFile",
    ),
    "sensor_msgs/CompressedImage": ("std_msgs/Header",),
    "visualization_msgs/MarkerArray": ("visualization_msgs/Marker",),
}


def definition(name: str) -> str:
    """Return the concatenated definition of the message ``name`` (e.g. "sensor_msgs/Range")
    with every type it depends on, each once, depth first."""
    if name not in _TEXT:
        raise KeyError(f"no definition of {name!r}")
    order: list[str] = []

    def visit(n: str) -> None:
        for dep in _USES.get(n, ()):
            if dep not in order:
                order.append(dep)
                visit(dep)

    visit(name)
    parts = [_TEXT[name]]
    parts += [f"{_SEP}\nMSG: {dep}\n{_TEXT[dep]}" for dep in order]
    return "".join(parts)


def schema_name(name: str) -> str:
    """Return the schema's name as ROS 2 writes it, ``package/msg/Type``, for ``package/Type``."""
    if name not in _TEXT:
        raise KeyError(f"no definition of {name!r}")
    package, type_ = name.split("/")
    return f"{package}/msg/{type_}"


#: rmw's "infinite" duration, as rosbag2 writes it.
_FOREVER = "    sec: 2147483647\n    nsec: 4294967295\n"


def qos_profiles(topic: str) -> str:
    """Return the channel's ``offered_qos_profiles`` as ``ros2 bag record`` writes it: one
    publisher's profile in rosbag2's YAML (rmw's enums: history 3 unknown with depth 0,
    reliability 1 reliable, durability 1 transient local for the :data:`LATCHED` topics and 2
    volatile for the others, liveliness 1 automatic, the durations infinite)."""
    durability = 1 if topic in LATCHED else 2
    return (
        f"- history: 3\n  depth: 0\n  reliability: 1\n  durability: {durability}\n"
        f"  deadline:\n{_FOREVER}  lifespan:\n{_FOREVER}  liveliness: 1\n"
        f"  liveliness_lease_duration:\n{_FOREVER}  avoid_ros_namespace_conventions: false"
    )
