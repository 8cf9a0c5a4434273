hw: comma.yaml
