"""Headless screenshot of a deltatwin recording as the Rerun viewer shows it (its blueprint).

Usage: python3 docs/screenshot_rrd.py RUN.rrd OUT.png [WAIT_S]

`rerun --headless --screenshot-to` shoots before a large recording has loaded (the main job's
47 MB came out empty); here the file is streamed into a headless viewer over gRPC and the
screenshot taken after WAIT_S seconds (default 30). Needs `rerun-sdk==0.36.3` and a Vulkan
driver (Debian's `mesa-vulkan-drivers` gives the software rasterizer lavapipe).
"""

import sys
import time

import rerun as rr
from rerun.experimental import ViewerClient


def main() -> None:
    path, out = sys.argv[1], sys.argv[2]
    wait_s = float(sys.argv[3]) if len(sys.argv) > 3 else 30.0
    viewer = ViewerClient.spawn(headless=True, hide_welcome_screen=True, port=9877)
    rr.init("deltatwin-screenshot")
    rr.connect_grpc("rerun+http://127.0.0.1:9877/proxy")
    rr.log_file_from_path(path)
    time.sleep(wait_s)
    viewer.save_screenshot(out)
    viewer.close()


if __name__ == "__main__":
    main()
