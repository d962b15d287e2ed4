# One address for every replica: port 80 inside the cluster (an Ingress or a LoadBalancer goes in
# front of it).
apiVersion: v1
kind: Service
metadata:
  name: image2mesh
  labels:
    app.kubernetes.io/name: image2mesh
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: image2mesh
  ports:
    - name: http
      port: 80
      targetPort: http
