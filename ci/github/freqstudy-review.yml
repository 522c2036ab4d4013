# A pull-request check for a repository of freqstudy studies (docs/review.md, "In CI"): copy
# this file to .github/workflows/ and review.sh to ci/ of that repository.
name: study review
on: pull_request
jobs:
  review:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
        with:
          fetch-depth: 0   # the base revision must be there for `freqstudy diff BASE:path`
      - uses: dtolnay/rust-toolchain@stable
      - name: Install freqstudy
        # The repository variable FREQSTUDY_GIT names where your organisation keeps freqstudy.
        run: cargo install --locked --git "${{ vars.FREQSTUDY_GIT }}" freqstudy
      - name: Golden tests
        run: freqstudy test scenarios
      - name: Keep the metric overlays of failed golden tests
        # `freqstudy test` writes <case>.new.csv and <case>.new.<channel>.svg beside each
        # golden file a case left (docs/testing.md).
        if: failure()
        uses: actions/upload-artifact@v4
        with:
          name: golden-failures
          path: tests/golden/**/*.new.*
      - name: Layout and engineering diff of the changed studies
        if: always()
        env:
          BASE: origin/${{ github.base_ref }}
        run: sh ci/review.sh
