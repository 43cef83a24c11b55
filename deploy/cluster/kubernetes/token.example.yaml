apiVersion: v1
kind: Secret
metadata:
  name: hover-token
stringData:
  token: change-me
