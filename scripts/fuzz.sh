#!/usr/bin/env bash
# A long run of the decoder fuzzing in nodes/tests/fuzz_decoders.rs (the test command runs a short
# one): HSR_FUZZ_SCALE times 2,000 mutated inputs per message type, 150 per bag... (default
# 500: about 19 M inputs); HSR_FUZZ_SEED picks another sequence. Prints inputs/s per target.
set -euo pipefail
cd "$(dirname "$0")/.."
export HSR_FUZZ_SCALE="${HSR_FUZZ_SCALE:-500}"
exec cargo test --release -p hsr_handover_nodes --test suite fuzz_decoders:: -- --nocapture
