"""The dashboard in a real browser: Debian's Chromium (``apt-get install chromium``; .ci/run
installs it) driven by Playwright through its ``executable_path`` (Playwright's own browser
downloads are not used). The test submits a tier run through the page's form, watches its
progress live on the run's page until it ends, sees its plot, and sees the queue page pick up a
run submitted elsewhere without a reload. With ``AXISPH_SCREENSHOTS`` set to a folder, it leaves
its screenshots there (docs/dashboard*.png were made so)."""

import os
import shutil
from pathlib import Path

import pytest

from tests.servers import QUICK

# The 1-D tier at 100 cells per radius to 2 ms: a few seconds of stepping (in few kernel calls,
# each reporting progress: while the active window of cells is small, the first covers most steps).
WATCHED = "model=1d\ndomain.size=auto\nresolution.particles_per_radius=100\ntime.t_end=2e-3"


@pytest.fixture(scope="module")
def browser():
    chromium = shutil.which("chromium")
    if chromium is None:
        if os.environ.get("CI"):
            pytest.fail("no chromium: .ci/run installs it with apt-get")
        pytest.skip("no chromium (apt-get install chromium)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        yield browser
        browser.close()


def shoot(page, name: str) -> None:
    folder = os.environ.get("AXISPH_SCREENSHOTS")
    if folder:
        page.screenshot(path=str(Path(folder) / name), full_page=True)


def test_dashboard_in_a_browser(shared_server, browser):
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    errors = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.goto(f"{shared_server.url}/ui")
    assert page.title() == "axisph: runs"

    # a mistake is told on the page, naming the field, and nothing is queued
    page.select_option("#case", "shock-tnt-8.3kg")
    page.fill("#overrides", "model=empirical\ncharges.0.mass=-1")
    page.click("button[type=submit]")
    page.wait_for_function("document.getElementById('submit-error').textContent.includes('set.charges.0.mass')")

    # a tier run submitted through the form, watched to its end on its page
    page.fill("#overrides", WATCHED)
    page.click("button[type=submit]")
    page.wait_for_url("**/ui/runs/*")
    run_id = page.url.rsplit("/", 1)[1]
    seen = []  # what the page showed of the run's progress events, as they came
    page.expose_function("seen", lambda text: seen.append(text))
    page.evaluate("""() => { const words = document.getElementById('words'), state = document.getElementById('state');
                             const note = () => window.seen(state.textContent + ' | ' + words.textContent);
                             note(); new MutationObserver(note).observe(words, {childList: true, subtree: true}); }""")
    page.wait_for_selector("img.plot", timeout=120_000)  # the page reloads itself when the run's stream ends
    assert page.text_content("#state") == "successful"
    assert seen[0].startswith(("accepted", "running")) and any("running | " in s and s != "running | " for s in seen), seen
    assert page.eval_on_selector_all("img.plot", "imgs => imgs.map(i => i.id)") == [
        "plot-gauges", "plot-bubbles", "plot-diagnostics"]  # the 1-D tier writes all three groups
    page.wait_for_function("[...document.querySelectorAll('img.plot')].every(i => i.complete && i.naturalWidth > 600)",
                           timeout=30_000)  # the plots, drawn
    csv = page.request.get(shared_server.url + page.get_attribute("a[href$='gauges?format=csv']", "href"))
    assert csv.ok and csv.text().startswith("# run_id: " + run_id)
    assert '"model": "1d"' in page.text_content("#case")
    shoot(page, "dashboard-run.png")

    # the queue page is live: a run submitted elsewhere appears and ends there without a reload
    page.goto(f"{shared_server.url}/ui")
    page.evaluate("window.notReloaded = true")
    other = shared_server.client.post("/runs", json=QUICK).json()["id"]
    page.wait_for_selector(f"#run-{other} .s-successful", timeout=60_000)
    assert page.evaluate("window.notReloaded") is True
    assert page.text_content(f"#run-{run_id} .status") == "successful"
    shoot(page, "dashboard.png")
    assert not errors, errors
    page.close()
