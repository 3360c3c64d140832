# Example workflow for your own CI (copy to .github/workflows/bench.yml).
# Runs the test suite on the default virtual bus, then the procedures on a
# SocketCAN virtual interface (vcan0), as a bench with real CAN hardware would use.
name: udrobot-bench
on: [push, pull_request]
jobs:
  test:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Load vcan and bring up vcan0
        run: |
          sudo apt-get update && sudo apt-get install -y "linux-modules-extra-$(uname -r)" || true
          sudo modprobe vcan
          sudo ip link add dev vcan0 type vcan
          sudo ip link set up vcan0
      - name: Test suite (default virtual bus; SocketCAN tests run because vcan0 exists)
        run: python3 -m venv .venv && .venv/bin/pip install -e '.[test]' && .venv/bin/python -m pytest
      - name: Procedures on socketcan:vcan0
        env:
          UDROBOT_TEST_BUS: socketcan:vcan0
        # --basetemp keeps the tests' run directories (telemetry, bus.log, report.html) under runs/
        run: .venv/bin/python -m pytest -m e2e tests/system/test_e2e_procedures.py --basetemp=runs/pytest --junitxml=runs/junit.xml
      - name: The procedures on socketcan:vcan0, as a user runs them (the bus load is printed first)
        run: |
          for name in ball bottle plant; do .venv/bin/bench run $name --bus socketcan:vcan0 --out runs/$name-vcan -q; done
      - name: The ball on socketcan:vcan0 without echoes (receive_own_messages=false, as a bus that echoes nothing)
        run: .venv/bin/bench run ball --bus socketcan:vcan0,receive_own_messages=false --out runs/ball-vcan-no-echo -q
      - name: SocketCAN tests (vcan0 exists here; they skip with "no vcan0 on this machine" elsewhere)
        run: .venv/bin/python -m pytest -m socketcan -rs tests
      - name: Keep the run directories
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: runs
          path: runs/
