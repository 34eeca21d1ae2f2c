"""A perception node on cyclonedds (a second DDS implementation, no ROS install): publishes
one scene as vision_msgs/Detection3DArray on `rt/<namespace>/scene` at a fixed rate until it
is killed. The scene is a JSON file: {"frame_id", "stamp": [sec, nanosec], "detections":
[{"class_id", "score", "center": [x, y, z], "size": [x, y, z], "frame_id"?}], "count"?}
(`count` repeats the first detection that many times: the 10,000-detection case).
Usage: perception.py SCENE.json NAMESPACE RATE_HZ"""
import json
import os
import sys
import time

from cyclonedds.core import Qos, Policy
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.topic import Topic
from cyclonedds.util import duration

import vision_idl as vm


def scene(spec):
    dets = [vm.detection(d["class_id"], d["center"], d["size"], d.get("score", 0.9), d.get("frame_id", ""))
            for d in spec["detections"]]
    if "count" in spec:
        dets = [dets[0]] * spec["count"]
    sec, nanosec = spec["stamp"]
    return vm.Detection3DArray(header=vm.Header(stamp=vm.Time(sec=sec, nanosec=nanosec),
                                                frame_id=spec["frame_id"]), detections=dets)


def main():
    with open(sys.argv[1]) as f:
        spec = json.load(f)
    ns, rate = sys.argv[2].strip("/"), float(sys.argv[3])
    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    name = f"rt/{ns}/scene" if ns else "rt/scene"
    topic = Topic(dp, name, vm.Detection3DArray)
    qos = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1)), Policy.History.KeepLast(1))
    writer = DataWriter(dp, topic, qos=qos)
    msg = scene(spec)
    print("perception: publishing", name, len(msg.detections), "detections", flush=True)
    while True:
        writer.write(msg)
        time.sleep(1.0 / rate)


if __name__ == "__main__":
    main()
