# expect: line 5: checks[0].eventually: only the functions abs, min, max may be called
scenario: expression_code
duration_s: 5
checks:
  - eventually: __import__('os').system('touch /tmp/pwned') == 0
