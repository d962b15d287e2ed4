# The bundle store, shared by every replica: it needs a ReadWriteMany storage class (NFS, CephFS,
# Amazon EFS, Azure Files, Filestore...); set storageClassName to yours. The shipped bundles are
# about 70 MB; each pushed version adds its own size.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: image2mesh-store
spec:
  accessModes:
    - ReadWriteMany
  resources:
    requests:
      storage: 10Gi
