#!/bin/sh
# kiwi-ident's command-line contract: simulate -> commission -> fit -> validate
# (with plots), a refused fit and a miswired robot. Usage: cli_test.sh KIWI_IDENT PARAMS_DIR WORK_DIR
set -eu
tool=$1
params=$2/ethon-realistic.csv
work=$3
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }

"$tool" simulate --params "$params" --perturb 9 --truth-out "$work/truth.csv" --coulomb 0.12 --seed 9 \
  --out "$work/capture.csv" > "$work/simulate.txt"
grep -q "^simulate: " "$work/simulate.txt" || fail "simulate printed no summary"
"$tool" commission "$work/capture.csv" --base "$params" > "$work/commission.txt" || fail "commission on good wiring"
grep -q "wiring as expected" "$work/commission.txt" || fail "commission: $(cat "$work/commission.txt")"

"$tool" fit "$work/capture.csv" --base "$params" --out "$work/identified.csv" > "$work/fit.txt" || {
  cat "$work/fit.txt"; fail "fit of a good capture"; }
grep -q "^# identified,R_1," "$work/identified.csv" || fail "no provenance header"
grep -q "^# regression,floor body,rows [0-9]*,condition number" "$work/identified.csv" || fail "no condition numbers"
grep -q "^m_r," "$work/identified.csv" || fail "no parameter rows"

"$tool" validate "$work/capture.csv" --params "$work/identified.csv" --plot-dir "$work/plots" > "$work/validate.txt" || {
  cat "$work/validate.txt"; fail "validate"; }
for output in wheel_speed_1 wheel_speed_2 wheel_speed_3 current_1 current_2 current_3; do
  grep -q "  $output " "$work/validate.txt" || fail "validate lists no $output"
done
for png in wheel_speeds currents; do
  [ -s "$work/plots/$png.png" ] || fail "no $png.png"
  head -c 4 "$work/plots/$png.png" | grep -q PNG || fail "$png.png is not a PNG"
done
# The identified file is a parameter file the other tools read: validating
# with it again (the same numbers) gives the same report.
"$tool" validate "$work/capture.csv" --params "$work/identified.csv" > "$work/validate2.txt"
cmp -s "$work/validate.txt" "$work/validate2.txt" || grep -v "^plot:" "$work/validate.txt" | cmp -s - "$work/validate2.txt" \
  || fail "validate is not repeatable"

# A held-out phase the model does not explain (wheel 1's current sense at half
# its gain there): validate falls below its threshold and fit refuses, exit 3,
# nothing written, though the fitting phases are the good capture's.
awk -F, 'BEGIN { OFS = "," } $1 == "validation" { $6 = $6 * 0.5 } { print }' "$work/capture.csv" > "$work/halved.csv"
status=0
"$tool" validate "$work/halved.csv" --params "$work/identified.csv" > "$work/halved-validate.txt" || status=$?
[ "$status" -eq 3 ] || fail "validate of a held-out phase the model misses: status $status, wanted 3"
grep -q "^validate: worst fit .* is below 90.00 %" "$work/halved-validate.txt" || fail "$(cat "$work/halved-validate.txt")"
status=0
"$tool" fit "$work/halved.csv" --base "$params" --out "$work/never.csv" > "$work/halved-fit.txt" || status=$?
[ "$status" -eq 3 ] || fail "fit with a held-out phase the model misses: status $status, wanted 3"
grep -q "^refused: held-out fit [0-9.]* % is below 90.00 %: the model does not explain the data; nothing written" \
  "$work/halved-fit.txt" || fail "$(cat "$work/halved-fit.txt")"
grep -Eq "^  current_1 +[0-9.]+ %" "$work/halved-fit.txt" || fail "the refused fit shows no fit per output"
[ ! -e "$work/never.csv" ] || fail "a refused fit wrote its file"

# A file that is not kiwi-ident's (the hidden truth has no Coulomb lines): exit 1, with why.
status=0
"$tool" validate "$work/capture.csv" --params "$work/truth.csv" > "$work/wrong.txt" 2>&1 || status=$?
[ "$status" -eq 1 ] || fail "validate with a file without Coulomb lines: status $status, wanted 1"
grep -q "not a file written by kiwi-ident fit" "$work/wrong.txt" || fail "$(cat "$work/wrong.txt")"

# The electrical phase alone: R, L, k_e identified, the rest the base file's and
# labelled so, what was not identified printed; validate refuses the file (no Coulomb).
"$tool" fit "$work/capture.csv" --base "$params" --out "$work/electrical.csv" --electrical-only \
  > "$work/electrical.txt" || { cat "$work/electrical.txt"; fail "fit --electrical-only"; }
grep -q "^not identified (electrical phase only): Theta_Sigma, B_Sigma, m_r, R_r" "$work/electrical.txt" \
  || fail "$(cat "$work/electrical.txt")"
grep -q "^validation: not run" "$work/electrical.txt" || fail "$(cat "$work/electrical.txt")"
for name in R_1 L_2 k_m_e_3; do
  grep -q "^# identified,$name," "$work/electrical.csv" || fail "--electrical-only: $name not identified"
done
for name in Theta_Sigma_1 B_Sigma_3 m_r Theta_z; do
  grep -q "^# not identified,$name," "$work/electrical.csv" || fail "--electrical-only: no not-identified $name"
done
! grep -q "^# identified,coulomb_" "$work/electrical.csv" || fail "--electrical-only: a Coulomb friction"
status=0
"$tool" validate "$work/capture.csv" --params "$work/electrical.csv" > "$work/electrical-validate.txt" 2>&1 || status=$?
[ "$status" -eq 1 ] || fail "validate of an electrical-only file: status $status, wanted 1"
grep -q "Coulomb friction comes from its blocks phase" "$work/electrical-validate.txt" \
  || fail "$(cat "$work/electrical-validate.txt")"

# The mechanics fitted with that file's R, L, k_e (the whole procedure on a
# drive ticking slower than the PWM rate): its values in the file, with their source.
"$tool" fit "$work/capture.csv" --base "$params" --out "$work/merged.csv" --electrical-from "$work/electrical.csv" \
  > "$work/merged.txt" || { cat "$work/merged.txt"; fail "fit --electrical-from"; }
grep -q "^R, L, k_e: those of $work/electrical.csv" "$work/merged.txt" || fail "$(cat "$work/merged.txt")"
for name in R_1 L_2 k_m_e_3; do
  [ "$(grep "^# identified,$name," "$work/merged.csv" | cut -d, -f3-4)" = \
    "$(grep "^# identified,$name," "$work/electrical.csv" | cut -d, -f3-4)" ] || fail "--electrical-from: $name not the file's"
done
grep -q "^# identified,Theta_Sigma_1," "$work/merged.csv" || fail "--electrical-from: Theta_Sigma not identified"
# A file that is not of the electrical phase alone is refused, with what to do.
status=0
"$tool" fit "$work/capture.csv" --base "$params" --out "$work/never.csv" --electrical-from "$work/truth.csv" \
  > "$work/not-electrical.txt" 2>&1 || status=$?
[ "$status" -eq 1 ] || fail "--electrical-from a plain parameter file: status $status, wanted 1"
grep -q "not a file written by kiwi-ident fit --electrical-only" "$work/not-electrical.txt" \
  || fail "$(cat "$work/not-electrical.txt")"
[ ! -e "$work/never.csv" ] || fail "a refused fit wrote its file"

# A miswired robot: the fit stops at commissioning, exit 4, nothing written.
"$tool" simulate --params "$params" --reverse-motor 3 --out "$work/miswired.csv" > /dev/null
status=0
"$tool" fit "$work/miswired.csv" --base "$params" --out "$work/never.csv" > "$work/miswired.txt" || status=$?
[ "$status" -eq 4 ] || fail "miswired fit: status $status, wanted 4"
grep -q 'motor 3 runs backwards: swap its leads or set `motor_3_polarity = -1`' "$work/miswired.txt" \
  || fail "$(cat "$work/miswired.txt")"
[ ! -e "$work/never.csv" ] || fail "a refused fit wrote its file"

# Too small an electrical excitation: refused, exit 3, nothing written.
awk -F, 'BEGIN { OFS = "," } $1 == "electrical" { $3 = $3 * 0.01 } { print }' "$work/capture.csv" > "$work/weak.csv"
status=0
"$tool" fit "$work/weak.csv" --base "$params" --out "$work/never.csv" > "$work/weak.txt" || status=$?
[ "$status" -eq 3 ] || fail "weak fit: status $status, wanted 3"
grep -q "refused: electrical phase, motor 1: excitation too small" "$work/weak.txt" || fail "$(cat "$work/weak.txt")"
[ ! -e "$work/never.csv" ] || fail "a refused fit wrote its file"
# A wheel that slips on the floor (a dusty floor under wheel 1): refused, exit 3,
# the wheel named, nothing written.
"$tool" simulate --params "$params" --coulomb 0.15 --seed 21 --wheel-grip 1:0.03 --out "$work/slipping.csv" > /dev/null
status=0
"$tool" fit "$work/slipping.csv" --base "$params" --out "$work/never.csv" > "$work/slipping.txt" || status=$?
[ "$status" -eq 3 ] || fail "slipping fit: status $status, wanted 3"
grep -q "refused: floor phase, wheel 1: .*the wheel slipped" "$work/slipping.txt" || fail "$(cat "$work/slipping.txt")"
[ ! -e "$work/never.csv" ] || fail "a refused fit wrote its file"
# What an electrical phase at a tick period identifies, as kiwidrive identify asks before its
# first run: L at the PWM rate (50 us), not at kiwi-fw's default 1 ms.
"$tool" identifiable --electrical-period-us 50 > "$work/identifiable.txt" || fail "identifiable at 50 us"
grep -q "^an electrical phase recorded every 50 us identifies R, L and k_e$" "$work/identifiable.txt" \
  || fail "$(cat "$work/identifiable.txt")"
"$tool" identifiable --electrical-period-us 1000 > "$work/identifiable.txt" || fail "identifiable at 1000 us"
grep -q "^an electrical phase recorded every 1000 us identifies R and k_e; L stays the base file's: it needs the PWM rate" \
  "$work/identifiable.txt" || fail "$(cat "$work/identifiable.txt")"
echo "kiwi-ident CLI: all checks passed"
