"""Read back what an otm run recorded, with the reference Python readers, and print one JSON object.

    python bridge_read.py mcap RUN.mcap      -> {"topics": {topic: count}, "schemas": {topic: [name, encoding]},
                                                 "reaction_steps": [...], "points": [n per message]}
    python bridge_read.py vtk DIR            -> {"series": {name: [(time, file, n_points, [fields])]}}
    python bridge_read.py rerun RUN.rrd      -> {"entities": {path: rows}, "timelines": {path: [names]}}
"""

import base64
import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path


def read_mcap(path):
    from mcap.reader import make_reader

    topics, schemas, steps, points, times = {}, {}, [], [], []
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None, "no summary: the file was not finished"
        for schema, channel, message in reader.iter_messages():
            topics[channel.topic] = topics.get(channel.topic, 0) + 1
            schemas[channel.topic] = [schema.name, schema.encoding, channel.message_encoding]
            body = json.loads(message.data)
            if channel.topic == "/otm/reaction":
                steps.append(body["step"])
                times.append(message.log_time)
            elif channel.topic == "/otm/points":
                data = base64.b64decode(body["data"])
                assert len(data) % body["point_stride"] == 0
                points.append(len(data) // body["point_stride"])
            json.loads(schema.data)  # the schema is JSON
    return {"topics": topics, "schemas": schemas, "reaction_steps": steps, "points": points,
            "times_sorted": times == sorted(times)}


def read_vtk(d):
    import meshio

    out = {}
    for pvd in sorted(Path(d).glob("*.pvd")):
        rows = []
        for ds in ET.parse(pvd).getroot().iter("DataSet"):
            m = meshio.read(Path(d) / ds.get("file"))
            rows.append([float(ds.get("timestep")), ds.get("file"), len(m.points), sorted(m.point_data)])
        out[pvd.stem] = rows
    return {"series": out}


def read_rerun(path):
    import rerun as rr
    from rerun.experimental import RrdReader

    assert rr.__version__ == "0.36.3", rr.__version__
    rows, timelines = {}, {}
    for chunk in RrdReader(path).stream():
        if chunk.is_static:
            continue
        p = "/" + chunk.entity_path.lstrip("/")
        rows[p] = rows.get(p, 0) + chunk.num_rows
        timelines[p] = sorted(set(timelines.get(p, [])) | set(chunk.timeline_names))
    return {"entities": rows, "timelines": timelines}


if __name__ == "__main__":
    kind, path = sys.argv[1], sys.argv[2]
    print(json.dumps({"mcap": read_mcap, "vtk": read_vtk, "rerun": read_rerun}[kind](path)))
