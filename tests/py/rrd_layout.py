"""Read a deltatwin .rrd with the Python rerun-sdk (same version as the crate) and print JSON:
the blueprint's views (display name, view class) and, for each recording entity with Scalars,
the number of rows and the number of series per row (one time column per entity).

usage: python3 rrd_layout.py FILE.rrd
"""
import json
import sys

import rerun as rr


def views(reader):
    out = []
    for store in reader.blueprints():
        bp = reader.stream(store=store).collect()
        entities = sorted(
            {str(c.entity_path) for c in bp.schema().component_columns()
             if str(c.component).endswith("ViewBlueprint:display_name")}
        )
        for e in entities:
            table = bp.reader(index="log_time", contents=e).to_arrow_table()
            name = next(n for n in table.schema.names if n.endswith("display_name"))
            kind = next(n for n in table.schema.names if n.endswith("class_identifier"))
            out.append([table.column(name).to_pylist()[0][0], table.column(kind).to_pylist()[0][0]])
    return sorted(out)


def series(reader):
    recording = reader.stream().collect()
    out = {}
    for c in recording.schema().component_columns():
        if str(c.component) != "Scalars:scalars":
            continue
        e = str(c.entity_path)
        table = recording.reader(index="sim_time", contents=e).to_arrow_table()
        cells = [cell for cell in table.column(f"{e}:Scalars:scalars").to_pylist() if cell is not None]
        out[e] = {"rows": len(cells), "width": sorted({len(cell) for cell in cells})}
    return out


def main():
    reader = rr.experimental.RrdReader(sys.argv[1])
    print(json.dumps({"views": views(reader), "series": series(reader)}))


if __name__ == "__main__":
    main()
