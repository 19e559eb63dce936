"""docs/serve.png: the page of ``polyshade serve`` as headless Chromium shows it.

    python bench/serve_screenshot.py [--preset "highlight between vertices"] [-o docs/serve.png]

Starts the server (``python -m polyshade serve --port 0``), opens the page
in Debian's chromium (headless, through chromedriver, with a fresh profile
and no network), chooses a lecture preset, waits for its frame and saves
the window.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--preset", default="highlight between vertices")
    ap.add_argument("-o", "--output", default=str(ROOT / "docs" / "serve.png"))
    ap.add_argument("--size", default="1600,1000", help="window width,height in CSS pixels")
    args = ap.parse_args(argv)

    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    from polyshade.files import publish

    proc = subprocess.Popen([sys.executable, "-m", "polyshade", "serve", "--port", "0"], cwd=ROOT,
                            stdout=subprocess.PIPE, text=True)
    profile = tempfile.mkdtemp(prefix="polyshade-chromium-")
    driver = None
    try:
        url = proc.stdout.readline().split()[2]
        opts = webdriver.ChromeOptions()
        opts.binary_location = "/usr/bin/chromium"
        for a in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--hide-scrollbars", f"--user-data-dir={profile}", f"--window-size={args.size}"):
            opts.add_argument(a)
        driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
        driver.get(url)

        def frames():
            return driver.execute_script("return window.polyshade ? window.polyshade.frames : 0") or 0

        def wait_for(n):
            t0 = time.time()
            while time.time() - t0 < 300:
                if driver.execute_script(f"return window.polyshade && window.polyshade.frames > {n} && "
                                         f"window.polyshade.inFlight === null && !window.polyshade.waiting"):
                    return
                time.sleep(0.1)
            raise SystemExit("serve_screenshot: no frame came")

        wait_for(0)
        n = frames()
        Select(driver.find_element(By.ID, "preset")).select_by_visible_text(args.preset)
        wait_for(n)
        time.sleep(0.5)
        png = driver.get_screenshot_as_png()
        publish(args.output, png, force=True)
        print(f"wrote {args.output} ({driver.current_url})")
    finally:
        if driver is not None:
            driver.quit()
        proc.terminate()
        proc.wait(timeout=30)
        shutil.rmtree(profile, ignore_errors=True)


if __name__ == "__main__":
    main()
