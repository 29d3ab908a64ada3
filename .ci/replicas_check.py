"""Two regionmap replicas on one database behave as one service: the container smoke test's check.

usage: python .ci/replicas_check.py URL_A URL_B   (exit 1 with the reasons when they do not)

Stores a sample map through A and reads it through B, races PATCHes of one region through
both (exactly one may win, the rest get 412), merges through B and reads the merge through
A, previews a threshold through each, and finds both replicas' /metrics counting.
"""

from __future__ import annotations

import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx

SAMPLES = Path(__file__).resolve().parents[1] / "sample_maps"
RACERS = 8


def _regions(url: str, map_id: int) -> tuple[int, list[dict]]:
    r = httpx.get(f"{url}/v1/maps/{map_id}/regions", timeout=60)
    r.raise_for_status()
    features = [f for f in r.json()["features"] if f["properties"]["kind"] == "region"]
    return int(r.headers["etag"].strip('"')), features


def check(a: str, b: str) -> list[str]:
    problems: list[str] = []
    files = {"yaml": ("floorplan.yaml", (SAMPLES / "floorplan.yaml").read_bytes(), "application/yaml"),
             "image": ("floorplan.pgm", (SAMPLES / "floorplan.pgm").read_bytes(), "image/x-portable-graymap")}
    stored = httpx.post(f"{a}/v1/maps?name=replicas", files=files, timeout=120)
    if stored.status_code != 201:
        return [f"POST /v1/maps through A: {stored.status_code} {stored.text}"]
    map_id = stored.json()["id"]
    version, regions = _regions(b, map_id)
    if version != 1 or not regions:
        problems.append(f"B reads map {map_id} at version {version} with {len(regions)} regions")
    rid = regions[0]["properties"]["id"]

    def patch(k: int) -> int:
        url = (a, b)[k % 2]
        r = httpx.patch(f"{url}/v1/maps/{map_id}/regions/{rid}", json={"name": f"racer {k}"},
                        headers={"If-Match": f'"{version}"'}, timeout=60)
        return r.status_code

    with ThreadPoolExecutor(RACERS) as pool:
        statuses = sorted(pool.map(patch, range(RACERS)))
    if statuses != [200] + [412] * (RACERS - 1):
        problems.append(f"{RACERS} PATCHes at version {version} through both answered {statuses}")
    version, regions = _regions(a, map_id)
    names = {f["properties"]["id"]: f["properties"]["name"] for f in regions}
    if version != 2 or not str(names.get(rid, "")).startswith("racer "):
        problems.append(f"after the race A reads version {version}, region {rid} named {names.get(rid)!r}")

    pair = sorted(names)[:2]
    merged = httpx.post(f"{b}/v1/maps/{map_id}/regions/merge", json={"regions": pair},
                        headers={"If-Match": f'"{version}"'}, timeout=60)
    if merged.status_code != 200:
        problems.append(f"merge {pair} through B: {merged.status_code} {merged.text}")
    version_a, regions_a = _regions(a, map_id)
    if version_a != version + 1 or len(regions_a) != len(regions) - 1:
        problems.append(f"after B merged {pair}, A reads version {version_a} with {len(regions_a)} regions")

    for name, url in (("A", a), ("B", b)):
        r = httpx.post(f"{url}/v1/maps/{map_id}/segmentation?frame=pixel",
                       json={"params": {"threshold": 0.5}, "dry_run": True}, timeout=60)
        if r.status_code != 200 or not r.json().get("regions", {}).get("features"):
            problems.append(f"slider preview through {name}: {r.status_code} {r.text[:200]}")
        metrics = httpx.get(f"{url}/metrics", timeout=30).text
        if 'regionmap_http_requests_total{method="GET",route="/v1/maps/{map_id}/regions",status="200"}' \
                not in metrics:
            problems.append(f"{name}'s /metrics does not count its reads")
    return problems


def main() -> int:
    a, b = sys.argv[1:3]
    problems = check(a.rstrip("/"), b.rstrip("/"))
    for p in problems:
        print(f"replicas: {p}", file=sys.stderr)
    if not problems:
        print(f"replicas: {a} and {b} behave as one service", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
