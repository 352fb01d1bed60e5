# Nightly reproduction, the way users run it: `splat reproduce --level coarse` as a matrix of
# shards (paper and verification cases spread over the jobs), merged by `splat report`, and
# the report published as an artifact. Exit code 1 (a comparison fails) still uploads.
name: nightly reproduction
on:
  schedule:
    - cron: "0 2 * * *"
  workflow_dispatch: {}

env:
  SHARDS: 4
  LEVEL: coarse

jobs:
  shard:
    runs-on: ubuntu-latest
    timeout-minutes: 300
    strategy:
      fail-fast: false
      matrix:
        shard: [1, 2, 3, 4]
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
      - run: cargo build --release
      - name: reproduce shard ${{ matrix.shard }}/${{ env.SHARDS }}
        run: |
          set +e
          ./target/release/splat reproduce --level "$LEVEL" --no-frames \
            --shard "${{ matrix.shard }}/$SHARDS" --out "out/$LEVEL"
          code=$?
          # 0: all pass, 1: a comparison fails (the merged report says which); else an error.
          [ "$code" -le 1 ]
      - uses: actions/upload-artifact@v4
        with:
          name: shard-${{ matrix.shard }}
          path: out/
          retention-days: 7

  report:
    needs: shard
    if: always()
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
      - run: cargo build --release
      - uses: actions/download-artifact@v4
        with:
          path: shards
      - name: merge the shards into one folder
        run: |
          mkdir -p "out/$LEVEL"
          for d in shards/shard-*/"$LEVEL"; do cp -r "$d"/. "out/$LEVEL"/; done
      - name: splat report
        run: ./target/release/splat report "out/$LEVEL"
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: report-${{ env.LEVEL }}
          path: |
            out/${{ env.LEVEL }}/index.html
            out/${{ env.LEVEL }}/index.md
            out/${{ env.LEVEL }}/summary.json
            out/${{ env.LEVEL }}/figures/
