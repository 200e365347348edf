"""Read a deltatwin .rrd with the Python rerun-sdk (same version as the crate) and print JSON:
every static bar chart entity with its values and abscissa ("bars"), and the blueprint's views
("views", as rrd_layout.py prints them): one interpreter start per recording.

usage: python3 rrd_bars.py FILE.rrd
"""
import json
import os
import sys

import rerun as rr

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rrd_layout import views  # noqa: E402


def main():
    reader = rr.experimental.RrdReader(sys.argv[1])
    recording = reader.stream().collect()
    entities = sorted(
        {str(c.entity_path) for c in recording.schema().component_columns()
         if str(c.component) == "BarChart:values"}
    )
    out = {}
    for e in entities:
        table = recording.reader(index=None, contents=e).to_arrow_table()

        def tensor(name):
            col = f"{e}:BarChart:{name}"
            if col not in table.schema.names:
                return None
            cell = next(c for c in table.column(col).to_pylist() if c is not None)
            # NaN (a figure that does not exist) as null: JSON has no NaN.
            return [float(v) if v == v else None for v in cell[0]["buffer"]]

        out[e] = {"values": tensor("values"), "abscissa": tensor("abscissa")}
    print(json.dumps({"bars": out, "views": views(reader)}))


if __name__ == "__main__":
    main()
