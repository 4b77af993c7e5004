# Progress for the shell front ends (sourced by tools/stress; ./servo bench pipes through progress_filter):
# the same two forms as common/progress.hpp -- a bar redrawn in place with the ETA on a terminal, plain
# lines in the tools' log format otherwise (at the start, at most every 10 s, at the end).
# ETA = elapsed * (total - done) / done (the mean rate so far).

progress_clock() { local s=$1; printf '%d:%02d' $((s / 60)) $((s % 60)); }

# progress_show WHAT DONE TOTAL START_SECONDS [NOTE]
progress_show() {
  local what=$1 done=$2 total=$3 start=$4 note=${5:-}
  local elapsed=$((SECONDS - start)) eta="?"
  ((done > 0)) && eta=$(progress_clock $((elapsed * (total - done) / done)))
  if [[ -t 2 ]]; then
    local width=30 fill=$((total > 0 ? 30 * done / total : 0))
    local bar; bar=$(printf '%*s' "$fill" '' | tr ' ' '#')$(printf '%*s' $((width - fill)) '' | tr ' ' '.')
    printf '\r%s [%s] %d/%d elapsed %s ETA %s %s\033[K' "$what" "$bar" "$done" "$total" \
      "$(progress_clock "$elapsed")" "$eta" "$note" >&2
    ((done >= total)) && printf '\n' >&2
  else
    if ((done == 0 || done >= total || SECONDS - ${PROGRESS_LAST:-0} >= 10)); then
      PROGRESS_LAST=$SECONDS
      echo "$(date '+%Y-%m-%d %H:%M:%S.000') [progress] [info] $what: $done/$total, elapsed $(progress_clock "$elapsed"), ETA $eta${note:+ ($note)}" >&2
    fi
  fi
}

# progress_wait PID WHAT SECONDS: shows the progress of a process expected to take SECONDS, until it ends.
progress_wait() {
  local pid=$1 what=$2 total=$3 start=$SECONDS
  progress_show "$what" 0 "$total" "$start"
  while kill -0 "$pid" 2>/dev/null; do
    sleep 1
    local done=$((SECONDS - start))
    ((done >= total)) && done=$((total - 1))  # still running past the estimate: not done yet
    ((total > 1)) && progress_show "$what" "$done" "$total" "$start"
  done
  progress_show "$what" "$total" "$total" "$start"
}

# progress_filter TOTAL WHAT: passes Google Benchmark's console output through unchanged and counts the
# result lines (first field a benchmark name, then a number) towards TOTAL.
progress_filter() {
  local total=$1 what=$2 start=$SECONDS done=0 line
  progress_show "$what" 0 "$total" "$start"
  while IFS= read -r line; do
    printf '%s\n' "$line"
    if [[ "$line" =~ ^(BM_|[A-Za-z_][A-Za-z0-9_]*/)[^[:space:]]*[[:space:]]+[0-9.]+[[:space:]] ]] && ((done < total)); then
      done=$((done + 1))
      progress_show "$what" "$done" "$total" "$start" "${line%% *}"
    fi
  done
  ((done < total)) && progress_show "$what" "$total" "$total" "$start" "done"
  return 0
}
