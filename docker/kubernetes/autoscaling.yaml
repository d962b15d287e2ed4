# More replicas under load (CPU, against the request of 1 core each), never fewer than two; and
# never fewer than one while nodes are drained.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: image2mesh
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: image2mesh
  minReplicas: 2
  maxReplicas: 8
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      stabilizationWindowSeconds: 300
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: image2mesh
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: image2mesh
