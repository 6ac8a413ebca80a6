#!/bin/sh
# Closing the loop on robots the gains were not designed for: per perturbed
# robot, simulate -> fit -> kiwi-gains from the identified file -> kiwi-sim on
# the hidden truth, step-combined at the drive's 20 kHz.
#  - With the reference shaping the drive runs (its gain sets carry the
#    acceleration and jerk limits): the identified gains keep the twist
#    direction within 1 degree, the nominal file's gains do worse.
#  - The raw step (step-combined as named, no shaping): the rise is the LQR's
#    transient on unequal motors, off by 15-18 degrees even with gains designed
#    from the truth itself; the identified gains come within 1 degree of
#    those, the nominal file's do worse.
# Usage: closed_loop_test.sh KIWI_IDENT KIWI_GAINS KIWI_SIM PARAMS_DIR WORK_DIR
set -eu
ident=$1
gains=$2
sim=$3
params=$4/ethon-realistic.csv
work=$5
rate_hz=20000
limit_deg=1.0
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }

# The one metric: kiwi-sim's largest angle between the weighted twist
# (xi, eta, l*omega) and the command, once the twist is past 10 % of it.
twist_direction_error() {
  sed -n 's/^ *"twist_direction_error_deg": *\([-0-9.e+]*\),*$/\1/p' "$1"
}

# seed:Coulomb [N*m], as the accuracy test identifies them.
for robot in 4:0.1 7:0.2; do
  seed=${robot%%:*}
  coulomb=${robot#*:}
  dir="$work/seed$seed"
  mkdir -p "$dir"
  "$ident" simulate --params "$params" --perturb "$seed" --truth-out "$dir/truth.csv" --coulomb "$coulomb" \
    --seed "$seed" --out "$dir/capture.csv" > "$dir/simulate.txt"
  "$ident" fit "$dir/capture.csv" --base "$params" --out "$dir/identified.csv" > "$dir/fit.txt" || {
    cat "$dir/fit.txt"; fail "seed $seed: fit"; }
  for design in identified nominal truth; do
    case $design in
      identified) source_file=$dir/identified.csv ;;
      nominal) source_file=$params ;;
      truth) source_file=$dir/truth.csv ;;
    esac
    "$gains" --params "$source_file" --rate "$rate_hz" --gain-file "$dir/$design.gains.txt" \
      || fail "seed $seed: kiwi-gains from $design"
    for shaping in on off; do
      "$sim" --params "$dir/truth.csv" --gains "$dir/$design.gains.txt" --rate "$rate_hz" \
        --scenario step-combined --shaping "$shaping" --json > "$dir/$design.shaping-$shaping.json" \
        || fail "seed $seed: kiwi-sim with $design gains, shaping $shaping"
      [ -n "$(twist_direction_error "$dir/$design.shaping-$shaping.json")" ] \
        || fail "seed $seed: no twist_direction_error_deg in $dir/$design.shaping-$shaping.json"
    done
  done
  for shaping in on off; do
    identified=$(twist_direction_error "$dir/identified.shaping-$shaping.json")
    nominal=$(twist_direction_error "$dir/nominal.shaping-$shaping.json")
    truth=$(twist_direction_error "$dir/truth.shaping-$shaping.json")
    echo "seed $seed (Coulomb $coulomb N*m), step-combined, shaping $shaping, $rate_hz Hz," \
      "twist_direction_error_deg: nominal gains $nominal, identified gains $identified, truth's gains $truth"
    awk -v i="$identified" -v n="$nominal" 'BEGIN { exit !(n > i) }' \
      || fail "seed $seed, shaping $shaping: nominal gains ($nominal deg) not worse than identified ($identified deg)"
  done
  identified=$(twist_direction_error "$dir/identified.shaping-on.json")
  awk -v e="$identified" -v l="$limit_deg" 'BEGIN { exit !(e <= l) }' \
    || fail "seed $seed, shaping on: identified gains $identified deg > $limit_deg deg"
  identified=$(twist_direction_error "$dir/identified.shaping-off.json")
  truth=$(twist_direction_error "$dir/truth.shaping-off.json")
  awk -v i="$identified" -v t="$truth" -v l="$limit_deg" 'BEGIN { d = i - t; exit !(d <= l && -d <= l) }' \
    || fail "seed $seed, raw step: identified gains $identified deg, truth's gains $truth deg, more than $limit_deg deg apart"
done
echo "closed loop: identified gains within $limit_deg deg (shaped) and within $limit_deg deg of the truth's gains (raw step), nominal gains worse"
