# expect: line 3: duration_s: the tag 'tag:yaml.org,2002:python/object/apply:os.system' is not allowed
scenario: python_tag
duration_s: !!python/object/apply:os.system ["touch /tmp/pwned"]
