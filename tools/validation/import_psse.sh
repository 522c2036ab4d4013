#!/bin/sh
# Regenerates the imported modules scenarios/validation/psse/*.study from the PSS/E benchmark
# cases (tests/reference/psse). The studies that use them, scenarios/validation/psse_*.study,
# add the event, the load representation and the channels: PSS/E converted the loads after
# its power flow (tests/reference/README.md), which the studies repeat with
# `loads constant impedance` (or `constant current`, `constant power` for LOAD).
#
#   tools/validation/import_psse.sh [REFERENCE_DIR]
set -eu
ref=${1:-tests/reference/psse}
out=scenarios/validation/psse
mkdir -p "$out"
cargo build --release --quiet
fs=./target/release/freqstudy
$fs import psse "$ref/Test01/OMIB.raw" "$ref/Test01/OMIB.dyr" -o "$out/test01.study"
for case in GENROU GENROE GENSAL GENSAE SEXS HYGOV TGOV1 GAST; do
    lower=$(echo "$case" | tr 'A-Z' 'a-z')
    $fs import psse "$ref/$case/ThreeBusMulti.raw" "$ref/$case/ThreeBus_$case.dyr" -o "$out/$lower.study"
done
$fs import psse "$ref/DEGOV/ThreeBusMulti.raw" "$ref/DEGOV/ThreeBus_DEGOV_nodelay.dyr" -o "$out/degov.study"
$fs import psse "$ref/DEGOV/ThreeBusMulti.raw" "$ref/DEGOV/ThreeBus_DEGOV_delay.dyr" -o "$out/degov_delay.study"
# DEGOV1's two files differ only in M; the study takes the other as a case.
$fs import psse "$ref/DEGOV1/ThreeBusMulti.raw" "$ref/DEGOV1/ThreeBus_DEGOV1_nodelay_flag0.dyr" -o "$out/degov1.study"
# PIDGOV's two files differ only in the feedback flag; the study takes the other as a case.
$fs import psse "$ref/PIDGOV/ThreeBusMulti.raw" "$ref/PIDGOV/ThreeBus_PIDGOV_PowerFlag.dyr" -o "$out/pidgov.study"
$fs import psse "$ref/WPIDHY/ThreeBusMulti.raw" "$ref/WPIDHY/ThreeBus_WPIDHY.dyr" -o "$out/wpidhy.study"
# GGOV1: no benchmark exists; the GAST case with its governor record replaced by a GGOV1 one.
$fs import psse "$ref/GAST/ThreeBusMulti.raw" tests/import/ggov1/ThreeBus_GGOV1.dyr -o "$out/ggov1.study"
# HYGOV2: no benchmark exists; the HYGOV case with its governor record replaced by a HYGOV2 one.
$fs import psse "$ref/HYGOV/ThreeBusMulti.raw" tests/import/hygov2/ThreeBus_HYGOV2.dyr -o "$out/hygov2.study"
# ST6B: GENROU + ST6B (OEL 0); case data only, no trace is published.
$fs import psse "$ref/ST6B/ThreeBusMulti.raw" "$ref/ST6B/ThreeBus_ST6B.dyr" -o "$out/st6b.study"
# ST8C: GENROU + ST8C (ICONs 0: no limiter inputs, SW1 0); case data only, no trace is published.
$fs import psse "$ref/ST8C/ThreeBusMulti.raw" "$ref/ST8C/ThreeBus_ST8C.dyr" -o "$out/st8c.study"
$fs import psse "$ref/LOAD/ThreeBusMulti.raw" "$ref/LOAD/ThreeBus_GENROU.dyr" -o "$out/load.study"
# IEEEST's two files differ only in the IEEEST record; the study takes the filter as a case.
$fs import psse "$ref/IEEEST/ThreeBusMulti.raw" "$ref/IEEEST/ThreeBus_IEEEST.dyr" -o "$out/ieeest.study"
# STAB1: the RAW file says 50 Hz, but the PSS/E trace was run at PSS/E's base frequency of
# 60 Hz (docs/validation.md, STAB1): the module runs at 60 Hz as PSS/E did.
$fs import psse "$ref/STAB1/OMIB_SSS.raw" "$ref/STAB1/OMIB_SSS.dyr" -o "$out/stab1.study"
sed -i 's/^system "OMIB_SSS.raw" { frequency 50 Hz /system "OMIB_SSS.raw" { frequency 60 Hz /' "$out/stab1.study"
# PSS2A, PSS2B, PSS2C: the source sets bus 1's GENROU + SEXS + stabiliser in code (reference
# README); OMIB_PSS2x.dyr write those parameters as DYR records on the same RAW file.
for c in PSS2A PSS2B; do
    lower=$(echo "$c" | tr 'A-Z' 'a-z')
    $fs import psse "$ref/PSS2A/OMIB.raw" "$ref/PSS2A/OMIB_$c.dyr" -o "$out/$lower.study"
done
# RENA (REGCA1 + REECB1 + REPCA1 at bus 103, GENCLS H 0 at 102). The REF_FLAG trace ran on the
# RAW/DYR network (102 behind ZSORCE 1e-4 pu); its no-VFLAG twin differs only in REECB1's VFLAG,
# a case of the study. The default- and frequency-flag traces ran on the same network with an
# ideal source at 102 behind X = 5e-6 pu and REPCA1's Ki = 50 set in code (docs/validation.md,
# RENA): the module is the default-flag DYR's with those two values.
$fs import psse "$ref/RENA/ThreeBusRenewable.raw" "$ref/RENA/ThreeBus_REN_A_NOFREQFLAG_with_REF_FLAG.dyr" -o "$out/rena_ref.study"
$fs import psse "$ref/RENA/ThreeBusRenewable.raw" "$ref/RENA/ThreeBus_REN_A_DEFAULT_FLAG.dyr" -o "$out/rena.study"
sed -i 's/xs \( *\)0.0001 pu/xs \10.000005 pu/; s/Kp 18  Ki 5 /Kp 18  Ki 50 /' "$out/rena.study"
# AC1A: GENROU + ESAC1A; the saturated file differs only in E1, SE1, E2, SE2 (a case of the study).
$fs import psse "$ref/AC1A/ThreeBusMulti.raw" "$ref/AC1A/ThreeBus_ESAC1A.dyr" -o "$out/esac1a.study"
# EXST1: GENSAL + EXST1 + HYGOV on the four-bus TVC system.
$fs import psse "$ref/EXST1/TVC_System_32.raw" "$ref/EXST1/TVC_System.dyr" -o "$out/exst1.study"
# ESST1A: the EXST1 case with its EXST1 record replaced by an ESST1A (UEL 1, VOS 1), the data
# the reference's README gives for the PSS/E trace (the folder's DYR file holds the EXST1).
tmp=$(mktemp -d)
sed "s|^2 'EXST1' .*|2 'ESST1A' 1 1 1 0.01 5 -5 14.1421356237310 20 14.1421356237310 20 200 0.1 6.3 2.1 6 0 0.5 0.01 0.01 0.01 2.8 /|" \
    "$ref/ESST1A/TVC_System.dyr" > "$tmp/TVC_System_ESST1A.dyr"
grep -q "'ESST1A'" "$tmp/TVC_System_ESST1A.dyr"
$fs import psse "$ref/ESST1A/TVC_System_32.raw" "$tmp/TVC_System_ESST1A.dyr" -o "$out/esst1a.study"
rm -r "$tmp"
# CSVGN1: the benchmark RAW has a PV bus 3 and no generator there; tests/import/csvgn1.raw is
# that RAW with the SVC as PSS/E holds one (a generator record, P = 0, MBASE 500 MVA, ZSORCE
# 9999) and csvgn1.dyr adds the CSVGN1 record with the benchmark's parameters.
$fs import psse tests/import/csvgn1.raw tests/import/csvgn1.dyr -o "$out/csvgn1.study"
# DERA: DER_A (DERA1) at bus 102, bus 101 an ideal source behind X = 5e-6 pu (GENCLS H 0). The
# source sets the DER_A data in code; tests/import/dera1.dyr writes them as a DERA1 record with
# the trips off (docs/validation.md, DERA1), and the folder's DYR (GENCLS only) is not read.
$fs import psse "$ref/DERA/ThreeBusMulti.raw" tests/import/dera1.dyr -o "$out/dera1.study"
sed -i 's/xs \( *\)0.00001 pu/xs \10.000005 pu/' "$out/dera1.study"
# MultiGen: eight units of five kinds on one bus (no PSS/E trace is published).
$fs import psse "$ref/MultiGen/FourBusMulti.raw" "$ref/MultiGen/FourBus_multigen.dyr" -o "$out/multigen.study"
# The ANDES cross-checks (validation/andes/exciters.py): our DYR files on the same three-bus RAW.
for c in ESST3A_ST2CUT ESDC2A SCRX EXAC1 ESST4B; do
    lower=$(echo "$c" | tr "A-Z" "a-z")
    $fs import psse "$ref/SEXS/ThreeBusMulti.raw" "tests/reference/andes/exciters/ThreeBus_$c.dyr" -o "scenarios/validation/andes/$lower.study"
done
$fs fmt scenarios/validation/andes/*.study
# The canonical layout, as every shipped scenario (tests/fmt.rs checks it).
$fs fmt "$out"/*.study
