# bash completion for hybridsim (installed as share/bash-completion/completions/hybridsim).
# The flags come from the installed tool's own --help, so they never drift from it.
_hybridsim() {
  local cur=${COMP_WORDS[COMP_CWORD]} sub=run w
  local subs="run theory analyze sweep require plant digital help"
  if [ "$COMP_CWORD" -eq 1 ] && [[ $cur != -* ]]; then
    mapfile -t COMPREPLY < <(compgen -W "$subs" -- "$cur")
    return
  fi
  for w in "${COMP_WORDS[@]:1:COMP_CWORD-1}"; do
    case " $subs " in *" $w "*) sub=$w; break ;; esac
  done
  if [[ $cur == -* ]]; then
    local flags
    flags=$("${COMP_WORDS[0]}" "$sub" --help 2>/dev/null | grep -oE -- '(^|[ ,])--?[A-Za-z][A-Za-z0-9-]*' |
            sed 's/^[ ,]*//' | sort -u)
    mapfile -t COMPREPLY < <(compgen -W "$flags" -- "$cur")
  else
    mapfile -t COMPREPLY < <(compgen -f -- "$cur")
  fi
}
complete -o filenames -F _hybridsim hybridsim
