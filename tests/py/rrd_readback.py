"""Read a deltatwin .rrd with the Python rerun-sdk (same version as the crate) and print JSON:
the entity paths and, for each requested entity, its Scalars values on the sim_time timeline.

usage: python3 rrd_readback.py FILE.rrd [ENTITY ...]
"""
import json
import sys

import rerun as rr


def main():
    path = sys.argv[1]
    wanted = sys.argv[2:]
    recording = rr.experimental.RrdReader(path).stream().collect()
    schema = recording.schema()
    entities = sorted({str(c.entity_path) for c in schema.component_columns()})
    out = {"rerun_version": rr.__version__, "entities": entities, "series": {}}
    for e in wanted:
        table = recording.reader(index="sim_time", contents=e).to_arrow_table()
        col = f"{e}:Scalars:scalars"
        values = []
        for cell in table.column(col).to_pylist():
            if cell is not None:
                values.extend(cell)
        times = [t.total_seconds() if hasattr(t, "total_seconds") else t for t in table.column("sim_time").to_pylist()]
        out["series"][e] = {"values": values, "times_s": [float(t) / 1e9 if isinstance(t, int) else float(t) for t in times]}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
