"""Pins lingo-ros2's CDR bytes: builds the samples of runtime/ros2/examples/cdr_samples.rs
with rclpy (vision_msgs generated for it by scripts/check-ros2.sh) and vision_msgs also with
cyclonedds, serialises them with rclpy's `serialize_message` (cyclonedds' `serialize`), and compares each
body, after the 4-byte encapsulation header, with the bytes lingo-ros2 writes. Fast CDR leaves
alignment padding uninitialised (its bytes vary from run to run), so a byte may differ only where
lingo-ros2 wrote a zero, and rclpy must decode lingo-ros2's bytes into a message equal to its
own: same length, same fields, padding the only freedom.
Usage: cdr.py SAMPLES.jsonl"""
import json
import sys

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Vector3
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import CompressedImage
from std_msgs.msg import ColorRGBA, Header, String
from visualization_msgs.msg import Marker, MarkerArray, MeshFile, UVCoordinate

from vision_msgs.msg import BoundingBox3D, Detection3D, Detection3DArray, ObjectHypothesis, ObjectHypothesisWithPose

import vision_idl as vm

STAMP = (1_700_000_000, 123_456_789)
QZ, QW = 0.3826834323650898, 0.9238795325112867


def header():
    return Header(stamp=Time(sec=STAMP[0], nanosec=STAMP[1]), frame_id="table")


def pose(x, y):
    return Pose(position=Point(x=x, y=y, z=0.025), orientation=Quaternion(x=0.0, y=0.0, z=QZ, w=QW))


def detections_rclpy():
    """The Detection3DArray sample as an rclpy message."""
    p = pose(0.2, 0.1)
    hyp = ObjectHypothesisWithPose(hypothesis=ObjectHypothesis(class_id="red cube", score=0.875),
                                   pose=PoseWithCovariance(pose=p, covariance=[i * 0.5 for i in range(36)]))
    d = Detection3D(header=header(), results=[hyp],
                    bbox=BoundingBox3D(center=p, size=Vector3(x=0.05, y=0.04, z=0.03)), id="track-7")
    return Detection3DArray(header=header(), detections=[d])


def detections():
    """The same sample with cyclonedds' IDL types, serialised."""
    h = vm.Header(stamp=vm.Time(sec=STAMP[0], nanosec=STAMP[1]), frame_id="table")
    p = vm.Pose(position=vm.Point(x=0.2, y=0.1, z=0.025), orientation=vm.Quaternion(x=0.0, y=0.0, z=QZ, w=QW))
    hyp = vm.ObjectHypothesisWithPose(
        hypothesis=vm.ObjectHypothesis(class_id="red cube", score=0.875),
        pose=vm.PoseWithCovariance(pose=p, covariance=[i * 0.5 for i in range(36)]))
    d = vm.Detection3D(header=h, results=[hyp],
                       bbox=vm.BoundingBox3D(center=p, size=vm.Vector3(x=0.05, y=0.04, z=0.03)), id="track-7")
    return vm.Detection3DArray(header=h, detections=[d]).serialize()


def marker_array():
    m = Marker(header=header(), ns="objects", id=3, type=Marker.CUBE, action=Marker.ADD, pose=pose(0.7, 0.3),
               scale=Vector3(x=0.12, y=0.12, z=0.06), color=ColorRGBA(r=0.0, g=0.5, b=1.0, a=1.0),
               lifetime=Duration(sec=2, nanosec=500), frame_locked=True, points=[Point(x=1.0, y=2.0, z=3.0)],
               colors=[ColorRGBA(r=1.0, g=0.0, b=0.0, a=0.5)], texture_resource="tex",
               texture=CompressedImage(header=header(), format="png", data=bytes([1, 2, 3])),
               uv_coordinates=[UVCoordinate(u=0.25, v=0.75)], text="blue bowl", mesh_resource="mesh",
               mesh_file=MeshFile(filename="m.stl", data=bytes([9, 8])), mesh_use_embedded_materials=True)
    return [m]


def main():
    ours = {}
    with open(sys.argv[1]) as f:
        for line in f:
            s = json.loads(line)
            ours[s["type"]] = bytes.fromhex(s["hex"])
    marker = MarkerArray(markers=marker_array())
    pose_msg = PoseStamped(header=header(), pose=pose(0.3671875, 0.2890625))
    text = String(data='{"id": 1}')
    det = detections_rclpy()
    theirs = [
        ("vision_msgs/msg/Detection3DArray", "rclpy", serialize_message(det), det),
        ("vision_msgs/msg/Detection3DArray", "cyclonedds", detections(), None),
        ("visualization_msgs/msg/MarkerArray", "rclpy", serialize_message(marker), marker),
        ("geometry_msgs/msg/PoseStamped", "rclpy", serialize_message(pose_msg), pose_msg),
        ("std_msgs/msg/String", "rclpy", serialize_message(text), text),
    ]
    bad = 0
    for ty, who, b, msg in theirs:
        mine = ours.get(ty, b"")
        body = b[4:]
        differ = [i for i in range(min(len(body), len(mine))) if body[i] != mine[i]]
        if b[:4] != b"\x00\x01\x00\x00":
            print(f"FAIL {ty}: {who} wrote encapsulation {b[:4].hex()}, not CDR_LE")
            bad += 1
        elif len(body) != len(mine) or any(mine[i] != 0 for i in differ):
            print(f"FAIL {ty}: {who} {body.hex()}\n   lingo-ros2 {mine.hex()}")
            bad += 1
        elif msg is not None and deserialize_message(b[:4] + mine, type(msg)) != msg:
            print(f"FAIL {ty}: rclpy decodes lingo-ros2's bytes into another message")
            bad += 1
        else:
            pad = f", {len(differ)} padding bytes Fast CDR left unset" if differ else ""
            print(f"   {ty}: {len(body)} bytes, lingo-ros2 = {who}{pad}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
