# The sweep of docs/sweeps.md on a GitHub Actions matrix: one job builds the release
# binary, eight shards fly their slices with it, one job merges. Run from the Actions
# tab (workflow_dispatch); the merged sweep.csv and sweep.png are the `sweep` artifact.
name: sweep
on:
  workflow_dispatch:
jobs:
  build:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - run: cargo build --release --locked --bin morphsim
      - uses: actions/upload-artifact@v4
        with:
          name: morphsim
          path: target/release/morphsim
          if-no-files-found: error
  shard:
    needs: build
    runs-on: ubuntu-latest
    strategy:
      matrix:
        k: [0, 1, 2, 3, 4, 5, 6, 7]
    steps:
      # The scenario file; the binary comes from the build job.
      - uses: actions/checkout@v4
      - uses: actions/download-artifact@v4
        with:
          name: morphsim
          path: bin
      # Artifacts do not keep the executable bit.
      - run: chmod +x bin/morphsim
      - run: >
          bin/morphsim sweep missions/paper/controller-check.toml
          --set 'disturbance[0].moment_nm=0..200:20' --set 'disturbance[0].lift_n,disturbance[0].drag_n=50..150:50'
          --jobs 2 --shard ${{ matrix.k }}/8 --out shard-${{ matrix.k }}
      - uses: actions/upload-artifact@v4
        with:
          name: shard-${{ matrix.k }}
          path: shard-${{ matrix.k }}/shard.json
          if-no-files-found: error
  merge:
    needs: shard
    runs-on: ubuntu-latest
    steps:
      - uses: actions/download-artifact@v4
        with:
          name: morphsim
          path: bin
      # Each shard's artifact into its own directory shard-K/.
      - uses: actions/download-artifact@v4
        with:
          pattern: shard-*
      - run: chmod +x bin/morphsim && bin/morphsim sweep merge shard-* --out sweep
      - uses: actions/upload-artifact@v4
        with:
          name: sweep
          path: sweep/
