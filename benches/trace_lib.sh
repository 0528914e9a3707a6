# Sourced by benches/a72_estimate.sh and benches/model_check.sh: the two
# steps the A72 estimate and its check on x86-64 share.

# count_pcs OUT STDOUT QEMU [QEMU_OPTIONS...] PROGRAM [ARGS...]: runs the
# program under qemu user mode with one trace line per executed guest
# instruction (`-singlestep -d nochain,exec`), through a FIFO (nothing is
# stored), counted per PC into OUT (`a72_model.py count`); the program's
# stdout goes to STDOUT.
count_pcs() {
  local out=$1 stdout=$2
  shift 2
  local fifo=$out.fifo
  mkfifo "$fifo"
  python3 benches/a72_model.py count "$fifo" "$out" &
  local pid=$!
  "$1" -singlestep -d nochain,exec -D "$fifo" "${@:2}" >"$stdout"
  wait "$pid"
  rm -f "$fifo"
}

# stripe_rows H STRIPE_A STRIPE_B: the stripe's rows, as
# Span::from_fractions rounds them; row_bytes W FORMAT: a row's bytes.
stripe_rows() {
  python3 -c "h=$1; a=min(int($2*h+0.5),h-1); b=max(min(int($3*h+0.5),h),a+1); print(b-a)"
}
row_bytes() {
  if [ "$2" = yuyv ]; then echo $((($1 + 1) / 2 * 4)); else echo $(($1 * 3)); fi
}
