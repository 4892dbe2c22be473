"""Read a trajectory file back: with seamplan's reader, and with the independent `mcap` + `rosbags` stack.

Run: python examples/03_read_mcap.py FILE.mcap   (e.g. outputs/tee.mcap from `seamplan plan`)
"""

import sys

from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore

from pipeline.io.mcap_read import read_mcap

path = sys.argv[1]
loaded = read_mcap(path)
traj = loaded.trajectory
print(
    f"{path}: {len(traj)} samples at {traj.rate:g} Hz, {traj.duration:.2f} s, "
    f"joints {', '.join(traj.joint_names)}"
)
print(f"reconfigurations (plan summary): {loaded.summary['reconfigurations']}")

# Independent decoding of the ROS 2 messages (what a ROS tool would see), no seamplan code involved:
typestore = get_typestore(Stores.ROS2_HUMBLE)
with open(path, "rb") as f:
    reader = make_reader(f)
    for schema, _channel, message in reader.iter_messages(topics=["/joint_trajectory"]):
        msg = typestore.deserialize_cdr(message.data, schema.name)
        last = msg.points[-1]
        t_end = last.time_from_start.sec + 1e-9 * last.time_from_start.nanosec
        q_end = [round(float(v), 4) for v in last.positions]
        print(f"/joint_trajectory: {len(msg.points)} points, last at {t_end:.3f} s, q = {q_end}")
