"""Playing in the browser (pong-web --allow-control), in headless Chromium against the real
pong-server: the page creates a real-time world, the keyboard moves its paddles up and down
and holds them still on release, and the world is closed when the page goes. Without
--allow-control the gateway refuses the control commands with a clear error."""

import json
import time
import urllib.request

from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

from conftest import WebProcess, wait_for

# The played tile's frame history: per frame its episode, step and the top row of the left
# paddle: the start of the longest run of lit pixels down the column with the most lit pixels
# in the field's left eighth (the paddle is 30 px tall, the puck 4), wall rows (every pixel
# lit) left out.
READ_PADDLES = """
const tile = Array.from(window.pongWeb.tiles.values()).find((t) => t.node.classList.contains('played'));
if (!tile || tile.history.length === 0) return null;
return {world: tile.world, frames: tile.history.map((f) => {
  const wall = [];
  for (let y = 0; y < f.height; ++y) {
    let lit = 0;
    for (let x = 0; x < f.width; ++x) lit += f.pixels[y * f.width + x];
    wall.push(lit === f.width);
  }
  let best = {length: 0, top: -1};
  for (let x = 0; x < f.width / 8; ++x) {
    let run = 0;
    for (let y = 0; y < f.height; ++y) {
      run = !wall[y] && f.pixels[y * f.width + x] ? run + 1 : 0;
      if (run > best.length) best = {length: run, top: y - run + 1};
    }
  }
  return [f.episode, f.step, best.top];
})};
"""


# A command over the page's own WebSocket; the gateway's answers and the close code.
SEND_COMMAND = """
const done = arguments[arguments.length - 1];
const socket = new WebSocket('ws://' + location.host + '/ws');
const got = [];
socket.onopen = () => socket.send(arguments[0]);
socket.onmessage = (e) => got.push(JSON.parse(e.data));
socket.onclose = (e) => done({messages: got, code: e.code});
"""


def moves(frames, after):
    """The left paddle's moves between consecutive frames of one episode after the frame
    `after` (its [episode, step])."""
    marks = [i for i, f in enumerate(frames) if f[:2] == after[:2]]
    assert marks, "frame %s is still in the page's history" % (after,)
    later = frames[marks[-1]:]
    return [b[2] - a[2] for a, b in zip(later, later[1:]) if a[0] == b[0] and b[1] == a[1] + 1]


def hold(browser, key, seconds):
    ActionChains(browser).key_down(key).perform()
    time.sleep(seconds)
    ActionChains(browser).key_up(key).perform()


def worlds(web):
    with urllib.request.urlopen(web.url + "api/worlds", timeout=10) as response:
        return [w["id"] for w in json.load(response)["worlds"]]


def test_the_page_creates_a_world_and_the_keyboard_plays_it(gt_server, browser):
    web = WebProcess(gt_server, ["--allow-control"])
    try:
        browser.get(web.url)
        button = wait_for(lambda: browser.find_element(By.ID, "play-create").is_displayed()
                          and browser.find_element(By.ID, "play-create"), "the play button")
        button.click()
        start = wait_for(lambda: browser.execute_script(READ_PADDLES),
                         "the created world's frames")
        world = start["world"]
        wait_for(lambda: world in worlds(web), "the created world in the list")
        browser.find_element(By.TAG_NAME, "body").click()  # the keyboard goes to the page

        # Each key held for a second: while it is held the paddles move 2 px a step that way
        # (or rest against a wall), never the other way; released, they hold still.
        for key, way in ((Keys.ARROW_UP, -2), (Keys.ARROW_DOWN, 2)):
            before = browser.execute_script(READ_PADDLES)["frames"][-1]
            hold(browser, key, 1.0)
            held = moves(browser.execute_script(READ_PADDLES)["frames"], before)
            assert held.count(way) >= 10, (key, held)
            assert -way not in held, (key, held)
            time.sleep(0.3)  # the release reaches the world
            released = browser.execute_script(READ_PADDLES)["frames"][-1]
            time.sleep(0.7)
            still = moves(browser.execute_script(READ_PADDLES)["frames"], released)
            assert len(still) >= 10 and set(still) == {0}, (key, still)

        browser.get("about:blank")  # the page goes: its world is closed
        wait_for(lambda: world not in worlds(web), "the played world closed", timeout_s=20)
    finally:
        web.close()


def test_without_allow_control_the_gateway_refuses_to_control_a_world(web, browser):
    browser.get(web.url)
    assert not browser.find_element(By.ID, "play-section").is_displayed()
    for command in ('{"cmd": "create", "source": 0}',
                    '{"cmd": "act", "world": "12345", "action": "up"}'):
        answer = browser.execute_async_script(SEND_COMMAND, command)
        errors = [m for m in answer["messages"] if m["type"] == "error"]
        assert errors and "--allow-control" in errors[0]["message"], answer
        assert answer["code"] == 1008, answer
    assert worlds(web) == [], "no world was created"
