hw: d11_deep_typo_top.yaml.inc
