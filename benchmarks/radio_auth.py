"""Protocol v3's authentication, benchmarked (docs/radio-protocol.md "Version 3"):

    .venv/bin/python benchmarks/radio_auth.py [--packets 1000000] [--seed 1] [--json FILE]

1. The firmware's own receive checks (radio_proto_check + the parse of each role, SipHash-2-4), built for
   the host (benchmarks/radio_auth_host.c), against --packets hostile packets: guessed tags on valid
   fields, tags under another key, bit flips of genuine packets. Accepted must be 0.
2. The device cost on the emulator: cycles per MAC for a request and a reply
   (firmware/testimages/siphash_vectors.c), and one default fix's device-timed length.
3. Flash and RAM of the images (avr-size), and of the MAC code alone (avr-nm).
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import tempfile
from pathlib import Path

from ledloc.board.description import load_board
from ledloc.build import build_firmware, test_image
from ledloc.emu.bench import Bench, BoardImage
from ledloc.host.locate import locate
from ledloc.paths import REPO_ROOT
from ledloc.runs.bringup import emulated_scanner
from ledloc.runs.poses import default_pose

HERE = Path(__file__).resolve().parent
COMMON = REPO_ROOT / "firmware" / "common"
MAC_SYMBOLS = ("siphash24", "sip_rounds", "xor_input", "input_byte", "xor_word", "init_const",
               "round_steps", "tag_of", "radio_proto_check", "pairing_key_byte", "pairing_paired",
               "pairing_advance", "pairing_store")


def hostile(packets: int, seed: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "radio_auth_host"
        sources = [HERE / "radio_auth_host.c", COMMON / "radio_proto.c", COMMON / "siphash.c"]
        subprocess.run(["gcc", "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{COMMON}",
                        *map(str, sources), "-o", str(exe)], check=True)
        out = subprocess.run([str(exe), str(packets), str(seed)], capture_output=True, text=True,
                             timeout=3600)
    fields = dict(re.findall(r"(\w+)=([\d.]+)", out.stdout))
    if not fields:
        raise RuntimeError(f"radio_auth_host: {out.stdout}{out.stderr}")
    return {k: float(v) if "." in v else int(v) for k, v in fields.items()}


def mac_cycles(board) -> dict:  # noqa: ANN001
    mcu = board.scanner
    image = BoardImage(name="mcu", elf=test_image(board, "siphash_vectors"), mcu=mcu.mcu,
                       f_cpu_hz=mcu.f_cpu_hz, revision=board.revision, role="scanner", vcc_mv=mcu.vcc_mv,
                       avcc_mv=mcu.vcc_mv, aref_mv=mcu.vcc_mv)
    with Bench([image], uart_baud=mcu.uart_baud) as bench:
        bench.run_for(0.5)
        out = bench.uart_read("mcu").decode()
    return {int(n): int(c) for n, c in re.findall(r"^C (\d+) (\d+)\r$", out, re.M)}


def fix_ms(board) -> float:  # noqa: ANN001
    pose = default_pose(board)
    with emulated_scanner(board, build_firmware(board)) as (bench, client):
        bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
        return locate(client, board, "gray").scan_us / 1000


def sizes(board) -> dict:  # noqa: ANN001
    images = build_firmware(board)
    out = {}
    for role, elf in images.items():
        size = subprocess.run(["avr-size", str(elf)], capture_output=True, text=True, check=True).stdout
        text, data, bss = (int(v) for v in size.splitlines()[1].split()[:3])
        nm = subprocess.run(["avr-nm", "-S", str(elf)], capture_output=True, text=True, check=True).stdout
        mac = sum(int(parts[1], 16) for parts in map(str.split, nm.splitlines())
                  if len(parts) == 4 and parts[3] in MAC_SYMBOLS)
        out[role] = {"flash": text + data, "ram": data + bss, "mac_and_pairing_flash": mac}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--packets", type=int, default=1_000_000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--board", default="rev-a")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    board = load_board(args.board)
    result = {"hostile": hostile(args.packets, args.seed), "cycles_per_mac": mac_cycles(board),
              "fix_ms": fix_ms(board), "sizes": sizes(board)}
    f_mhz = board.scanner.f_cpu_hz / 1e6
    h = result["hostile"]
    print(f"hostile packets   {h['packets']}: accepted {h['accepted']} (tag {h['tag']}, "
          f"length {h['length']}), {h['ns_per_packet']:.0f} ns each on this host")
    for n, c in sorted(result["cycles_per_mac"].items()):
        print(f"MAC of {n:2d} bytes  {c} cycles = {c / f_mhz:.0f} us at {f_mhz:.0f} MHz")
    print(f"default fix       {result['fix_ms']:.1f} ms device-timed")
    for role, s in result["sizes"].items():
        print(f"{role:<8}          flash {s['flash']} B (MAC + pairing {s['mac_and_pairing_flash']} B), "
              f"static RAM {s['ram']} B")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
