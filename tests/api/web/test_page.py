"""The web page in real headless Chromium: it draws the sample map, shows each region's
most probable label, answers a query, and redraws when an observation arrives."""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.support.api_server import Server

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")

pytestmark = [
    pytest.mark.skipif(
        not CHROMIUM.exists(),
        reason="/usr/bin/chromium is absent (apt-get install -y chromium chromium-driver)",
    ),
    pytest.mark.server(sample=True),
    pytest.mark.slow,
]


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    profile = tempfile.mkdtemp(prefix="credalmap-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync",
                 "--disable-dev-shm-usage", f"--user-data-dir={profile}",
                 "--window-size=1200,900"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    driver.set_page_load_timeout(30)
    yield driver
    driver.quit()
    shutil.rmtree(profile, ignore_errors=True)


def wait(driver, condition, seconds: float = 20.0):
    from selenium.webdriver.support.ui import WebDriverWait

    return WebDriverWait(driver, seconds, poll_frequency=0.1).until(condition)


def page_texts(driver, selector: str, inner: str | None) -> dict[str, str]:
    """{data-region: text} of the elements matching ``selector`` (their ``inner`` child's
    text when given), read atomically in the page."""
    return driver.execute_script(
        """const [selector, inner] = arguments, out = {};
        for (const e of document.querySelectorAll(selector)) {
            const t = inner ? e.querySelector(inner) : e;
            out[e.dataset.region] = t ? t.textContent : null;
        }
        return out;""", selector, inner)


def test_page_shows_region_labels_and_follows_the_map(server: Server, browser) -> None:
    from selenium.webdriver.common.by import By

    regions = server.client.get("/maps/sample/regions").json()
    browser.get(server.url + "/?map=sample")
    wait(browser, lambda d: d.find_elements(By.CSS_SELECTOR, "#regions li"))

    # Every region's label on the page is the API's most probable label for it. The page
    # re-renders as events arrive, so it is read in one script run, never element by element.
    expected_labels = {str(r["id"]): r["label"] for r in regions}
    expected_svg = {str(r["id"]): f'{r["id"]}: {r["label"]}' for r in regions}
    wait(browser, lambda d: page_texts(d, "#regions li", ".region-label") == expected_labels)
    assert page_texts(browser, "#map text.region-label", None) == expected_svg
    circles = browser.find_elements(By.CSS_SELECTOR, "#map circle")
    assert len(circles) == sum(len(r["poses"]) for r in regions)

    # The query box asks the service.
    box = browser.find_element(By.ID, "query-input")
    box.clear()
    box.send_keys("P(Office | region 3)")
    browser.find_element(By.CSS_SELECTOR, "#query-form button").click()
    answer = server.client.get("/query", params={"q": "P(Office | region 3)"}).json()
    expected = f'[{answer["lower"]:.3f}, {answer["upper"]:.3f}]'
    wait(browser, lambda d: expected in d.find_element(By.ID, "query-result").text)
    # The page says what the interval and the posterior each are.
    assert "may lie outside the interval" in browser.find_element(By.ID, "query-result").text
    key = browser.find_element(By.ID, "regions-key").text
    assert "credal classification" in key and "exclude each other" in key

    # A new observation reaches the page through the event stream, without a reload.
    status = browser.find_element(By.ID, "status")
    count = int(status.get_attribute("data-observations"))
    response = server.client.post(
        "/maps/sample/observations", headers=server.auth(),
        json={"odometry": {"x": 30.0, "y": -0.6, "theta": 0.0},
              "objects": {"Chair": 4, "Table": 2, "Board": 1}})
    assert response.status_code == 201
    wait(browser, lambda d: d.find_element(By.ID, "status").get_attribute(
        "data-observations") == str(count + 1))
    assert len(browser.find_elements(By.CSS_SELECTOR, "#map circle")) == len(circles) + 1


def test_page_shows_the_question_and_answers_it_with_the_write_token(server: Server,
                                                                      browser) -> None:
    from selenium.webdriver.common.by import By

    from tests.api.web.test_language import STOPS, walk

    walk(server, "talk", STOPS)
    said = server.client.post("/maps/talk/descriptions", headers=server.auth(),
                              json={"text": "the kitchen is down the hall"})
    assert said.status_code == 201, said.text
    entropy = said.json()["groundings"][0]["entropy"]
    browser.get(server.url + "/?map=talk")
    wait(browser, lambda d: d.find_element(By.ID, "question-text").text)
    question = server.client.get("/maps/talk/question").json()  # the one the page shows
    assert browser.find_element(By.ID, "question-text").text == question["text"]
    assert not question["asked"]  # reading the page asked nothing
    items = browser.find_elements(By.CSS_SELECTOR, "#descriptions li")
    assert [i.text.split("”")[0].lstrip("“") for i in items] == ["the kitchen is down the hall"]
    yes = browser.find_element(By.ID, "answer-yes")
    assert not yes.is_displayed()  # no token typed in: no answering
    browser.find_element(By.ID, "token-input").send_keys(server.token)
    assert yes.is_displayed()
    yes.click()
    wait(browser, lambda d: d.find_element(By.ID, "question").get_attribute(
        "data-question") != question["id"])
    [grounding] = server.client.get("/maps/talk/descriptions").json()["groundings"]
    assert grounding["entropy"] < entropy
    answered = server.client.post("/maps/talk/answers", headers=server.auth(),
                                  json={"question_id": question["id"], "yes": True})
    assert answered.status_code == 409  # the page's click asked it, then answered it


def test_the_interactive_docs_render_offline_and_authorize_writes(server: Server,
                                                                   browser) -> None:
    """/docs (Swagger UI) and /redoc in a browser with no network: their assets come from
    the service; the Authorize button takes the write token and a write sent from the
    page carries it."""
    from selenium.webdriver.common.by import By

    server.client.post("/maps", json={"id": "from-docs"}, headers=server.auth())
    browser.get(server.url + "/docs")
    wait(browser, lambda d: d.find_elements(By.CSS_SELECTOR, ".opblock"))
    browser.find_element(By.CSS_SELECTOR, "button.authorize").click()
    field = wait(browser, lambda d: d.find_element(By.CSS_SELECTOR, ".modal-ux input"))
    field.send_keys(server.token)
    browser.find_element(By.CSS_SELECTOR, ".modal-ux button.authorize").click()
    browser.find_element(By.CSS_SELECTOR, ".modal-ux button.btn-done").click()

    ask = browser.find_element(By.ID, "operations-language-ask_maps__map_id__question_post")
    ask.find_element(By.CSS_SELECTOR, ".opblock-summary").click()
    wait(browser, lambda d: ask.find_element(By.CSS_SELECTOR, "button.try-out__btn")).click()
    ask.find_element(By.CSS_SELECTOR, "input[placeholder='map_id']").send_keys("from-docs")
    ask.find_element(By.CSS_SELECTOR, "button.execute").click()
    status = wait(browser, lambda d: ask.find_element(
        By.CSS_SELECTOR, ".live-responses-table tr.response .response-col_status"))
    assert status.text.split()[0] == "200"  # with the token (without it: 401)

    browser.get(server.url + "/redoc")
    wait(browser, lambda d: "Create Map" in d.find_element(By.TAG_NAME, "body").text)
